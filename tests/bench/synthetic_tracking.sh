#!/usr/bin/env bash
# Tracking on the synthetic camera as docs/vision.md reports it: 15 people, 600 frames, seeds
# 11, 21, 5 and 33, the default options and then hard shadows of a low sun; MOTA and IDF1 per
# seed and their means.
# usage: tests/bench/synthetic_tracking.sh [build/ci] [extra source options] [throng-eval flags]
# e.g. tests/bench/synthetic_tracking.sh build/ci "" --detector cnn
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/ci}
extra=${2:-}
flags=("${@:3}")
eval_exe="$build/server/vision/throng-eval"
for variant in "" ",shadow_softness=0,light_elevation=15"; do
  for seed in 11 21 5 33; do
    "$eval_exe" --source "synthetic:people=15,seed=$seed,frames=600$variant$extra" --json "${flags[@]}" 2>/dev/null |
      python3 -c "import json,sys; j=json.load(sys.stdin); print('%-40s seed %2d  mota %.3f  idf1 %.3f  f1 %.3f  ms %.1f' % ('${variant#,}' or 'default', $seed, j['mota'], j['idf1'], j['f1'], j['ms_per_frame_median']))"
  done
done | awk '{print} /mota/ {v=$1; m[v]+=$5; i[v]+=$7; n[v]++} END {for (v in m) printf "%-40s mean     mota %.3f  idf1 %.3f\n", v, m[v]/n[v], i[v]/n[v]}'
