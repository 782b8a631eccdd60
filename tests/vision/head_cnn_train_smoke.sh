#!/usr/bin/env bash
# The head network's training pipeline end to end, small: a few synthetic frames exported,
# a tiny run of the trainer, the loss must fall and the ONNX file and its report be written.
# Usage: head_cnn_train_smoke.sh EXPORTER SOURCE_DIR. Exits 77 (skipped) without Debian's
# PyTorch, ONNX and OpenCV Python packages (deploy/install-deps.sh --tests installs them).
set -euo pipefail
exporter=$1
root=$2
if ! /usr/bin/python3 -c "import torch, onnx, cv2" 2>/dev/null; then
  echo "skipped: /usr/bin/python3 lacks torch, onnx or cv2 (deploy/install-deps.sh --tests)"
  exit 77
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$exporter" --out "$work/synth" --scenes 4 --frames-per-scene 2 --seed 3
/usr/bin/python3 "$root/content/tools/head_cnn/train.py" --synthetic "$work/synth" \
  --samples 1600 --batch 16 --crop 128 --workers 0 --threads 1 --log-every 25 \
  --out "$work/tiny.onnx" --check-loss-falls
test -s "$work/tiny.onnx"
/usr/bin/python3 - "$work/tiny.report.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
assert r["format"] == "throng-head-cnn", r["format"]
assert r["samples_seen"] == 1600, r["samples_seen"]
allowed = {"Add", "Concat", "Constant", "Conv", "Relu", "Resize", "Sigmoid", "Slice"}
assert set(r["onnx_operators"]) <= allowed, r["onnx_operators"]
print("loss", r["loss"]["first"], "->", r["loss"]["last"])
PY
