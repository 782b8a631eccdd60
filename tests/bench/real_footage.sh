#!/usr/bin/env bash
# The vision stage on the real clips of ../shared/data against content/eval's hand labels, as
# docs/vision.md reports them: throng-eval --prime 100 --gt-points, no camera file, on every
# labelled frame, the validation frames (every other one) and the held-out frames (the last
# third, which the learned detector never trained on).
# usage: tests/bench/real_footage.sh [build/ci] [extra throng-eval flags, e.g. --detector cnn]
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/ci}
shift || true
extra=("$@")
eval_exe="$build/server/vision/throng-eval"
data=${THRONG_SHARED_DATA:-../shared/data}
run() {  # name source labels
  for set in "$3" "${3%.csv}.validation.csv" "${3%.csv}.heldout.csv"; do
    "$eval_exe" --source "$2" --prime 100 --gt-points "content/eval/$set" --json "${extra[@]}" 2>/dev/null |
      python3 -c "import json,sys; j=json.load(sys.stdin); print('%-10s %-34s f1 %.3f  precision %.3f  recall %.3f  count_mae %.2f  mean %.1f  frames %d  ms %.1f' % ('$1', '$set', j['point_f1'], j['point_precision'], j['point_recall'], j['count_mae'], j['mean_certain_labels'], j['labelled_frames'], j['ms_per_frame_median']))"
  done
}
run plaza "file:$data/plaza-overhead/plaza-first170.mp4" plaza-first170.csv
run zebra "file:$data/street-overhead/zebra-crossing.mp4" zebra-crossing.csv
run shopping "file:$data/street-overhead/shopping-street.mp4" shopping-street.csv
run pets "images:$data/pets2009-s3mf1/img/frame_%04d.jpg" pets2009-s3mf1.csv
