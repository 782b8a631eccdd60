#!/usr/bin/python3
"""Trains the head-centre network (model.py) on synthetic and hand-labelled real frames and
exports it to ONNX for the server's OpenCV DNN detector, with a report JSON beside it.

Loss: CenterNet's penalty-reduced focal loss on the heat map (Zhou, Wang and Kraehenbuehl 2019,
Eq. 1, alpha 2, beta 4) plus an L1 loss on log2 of the head's diameter at head cells (Eq. 2's
size term). Same seed, same data, same thread count: same model.
"""
import argparse
import json
import math
import os
import sys
import time

import cv2
import numpy as np
import torch
import torch.nn.functional as F

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import data  # noqa: E402
import model  # noqa: E402


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--synthetic", action="append", default=[],
                   help="a throng-export-synthetic folder (repeatable)")
    p.add_argument("--real", help="manifest of hand-labelled real clips (real.json)")
    p.add_argument("--data-root", default="../shared/data", help="where the real clips are")
    p.add_argument("--real-share", type=float, default=0.3,
                   help="share of samples cut from real frames when there are any")
    p.add_argument("--samples", type=int, default=200000, help="training samples seen")
    p.add_argument("--batch", type=int, default=32)
    p.add_argument("--crop", type=int, default=192)
    p.add_argument("--lr", type=float, default=3e-3)
    p.add_argument("--width", type=float, default=1.0, help="channel multiplier")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--workers", type=int, default=1, help="sample-making processes")
    p.add_argument("--out", required=True, help="ONNX file to write")
    p.add_argument("--report", help="report JSON (default: OUT with .report.json)")
    p.add_argument("--reference-input", help="PNG on which the report records the output")
    p.add_argument("--log-every", type=int, default=100, help="batches between log lines")
    p.add_argument("--check-loss-falls", action="store_true",
                   help="exit 3 unless the last batches' loss is under the first ones'")
    return p.parse_args(argv)


def focal_loss(logits, heat, weight):
    p = torch.sigmoid(logits).clamp(1e-4, 1 - 1e-4)
    pos = (heat >= 1.0).float()
    neg = 1.0 - pos
    pos_loss = -torch.log(p) * (1 - p)**2 * pos
    neg_loss = -torch.log(1 - p) * p**2 * (1 - heat)**4 * neg
    n = pos.sum().clamp(min=1.0)
    return ((pos_loss + neg_loss) * weight).sum() / n


class Samples(torch.utils.data.IterableDataset):
    def __init__(self, synthetic, real, args):
        self.synthetic, self.real, self.args = synthetic, real, args
        self.aug = data.Augment(crop=args.crop)

    def __iter__(self):
        info = torch.utils.data.get_worker_info()
        worker = info.id if info else 0
        rng = np.random.default_rng([self.args.seed, worker])
        real_share = self.args.real_share if len(self.real) else 0.0
        if not len(self.synthetic):
            real_share = 1.0
        while True:
            pool = self.real if rng.random() < real_share else self.synthetic
            frame = pool.frames[rng.integers(len(pool))]
            yield tuple(torch.from_numpy(a) for a in data.sample(frame, rng, self.aug))


def peaks(heat, threshold):
    """Cells that are their 3 x 3 neighbourhood's maximum and at least `threshold`: (y, x,
    score) refined to sub-cell by a parabola through each axis's neighbours."""
    pooled = cv2.dilate(heat, np.ones((3, 3), np.uint8))
    ys, xs = np.nonzero((heat >= pooled) & (heat >= threshold))
    out = []
    h, w = heat.shape
    for y, x in zip(ys, xs):
        dx = dy = 0.0
        if 0 < x < w - 1:
            a, b, c = heat[y, x - 1], heat[y, x], heat[y, x + 1]
            den = a - 2 * b + c
            dx = 0.5 * (a - c) / den if den < 0 else 0.0
        if 0 < y < h - 1:
            a, b, c = heat[y - 1, x], heat[y, x], heat[y + 1, x]
            den = a - 2 * b + c
            dy = 0.5 * (a - c) / den if den < 0 else 0.0
        out.append((y + dy, x + dx, float(heat[y, x])))
    return out


def match_frame(found, certain, doubtful, radius):
    """One-to-one, nearest pairs first; a doubtful label matched or not counts neither way."""
    labels = [(x, y, True) for x, y in certain] + [(x, y, False) for x, y in doubtful]
    pairs = sorted((math.hypot(fx - lx, fy - ly), i, j) for i, (fx, fy) in enumerate(found)
                   for j, (lx, ly, _) in enumerate(labels))
    used_f, used_l = set(), set()
    tp = matched_doubtful = 0
    for d, i, j in pairs:
        if d > radius or i in used_f or j in used_l:
            continue
        used_f.add(i)
        used_l.add(j)
        if labels[j][2]:
            tp += 1
        else:
            matched_doubtful += 1
    fp = len(found) - tp - matched_doubtful
    fn = len(certain) - tp
    return tp, fp, fn


def run_scale(frame, target_head_px=9.0, max_pixels=640 * 368):
    """The runtime's choice: heads at about target_head_px, within a pixel budget, never up."""
    h, w = frame.image.shape[:2]
    scale = min(1.0, target_head_px / frame.head_px, math.sqrt(max_pixels / (w * h)))
    return scale


def evaluate(net, frames, thresholds=(0.3, 0.4, 0.5, 0.6)):
    """Point precision, recall and F1 per threshold over `frames` (whole frames at the runtime's
    scale), matched within 3 % of the frame's width."""
    net.eval()
    counts = {t: [0, 0, 0] for t in thresholds}
    with torch.no_grad():
        for f in frames:
            scale = run_scale(f)
            h, w = f.image.shape[:2]
            image = cv2.resize(f.image, (max(1, round(w * scale)), max(1, round(h * scale))),
                               interpolation=cv2.INTER_AREA)
            heat = torch.sigmoid(net(torch.from_numpy(data.to_input(image)))[0, 0]).numpy()
            sx, sy = image.shape[1] / w, image.shape[0] / h
            for t in thresholds:
                found = [((x * model.STRIDE + (model.STRIDE - 1) / 2) / sx,
                          (y * model.STRIDE + (model.STRIDE - 1) / 2) / sy)
                         for y, x, _ in peaks(heat, t)]
                tp, fp, fn = match_frame(found, [tuple(p[:2]) for p in f.heads],
                                         [tuple(p) for p in f.doubtful], 0.03 * w)
                c = counts[t]
                c[0] += tp
                c[1] += fp
                c[2] += fn
    net.train()
    out = {}
    for t, (tp, fp, fn) in counts.items():
        p = tp / max(1, tp + fp)
        r = tp / max(1, tp + fn)
        out[f"{t:.2f}"] = {"precision": p, "recall": r, "f1": 2 * p * r / max(1e-9, p + r),
                           "tp": tp, "fp": fp, "fn": fn}
    return out


def export(net, path, opset=11):
    deployed = model.Deployed(model.fold_batch_norm(net)).eval()
    dummy = torch.zeros(1, 3, 368, 640)
    torch.onnx.export(deployed, dummy, path, opset_version=opset, input_names=["image"],
                      output_names=["heads"], dynamic_axes={"image": {2: "height", 3: "width"},
                                                            "heads": {2: "rows", 3: "cols"}},
                      do_constant_folding=True)
    import onnx
    m = onnx.load(path)
    onnx.checker.check_model(m)
    return deployed, sorted({n.op_type for n in m.graph.node})


def main(argv):
    args = parse_args(argv)
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    cv2.setNumThreads(1)
    t0 = time.time()
    synthetic = data.Dataset()
    for d in args.synthetic:
        synthetic.frames += data.load_synthetic(d).frames
    real_train = real_heldout = data.Dataset()
    if args.real:
        real_train = data.load_real(args.real, args.data_root, "train")
        real_heldout = data.load_real(args.real, args.data_root, "heldout")
    if not len(synthetic) and not len(real_train):
        raise SystemExit("no training frames: give --synthetic and/or --real")
    print(f"frames: {len(synthetic)} synthetic, {len(real_train)} real for training, "
          f"{len(real_heldout)} real held out ({time.time() - t0:.0f} s)", flush=True)

    net = model.HeadNet(args.width)
    loader = torch.utils.data.DataLoader(Samples(synthetic, real_train, args),
                                         batch_size=args.batch, num_workers=args.workers,
                                         persistent_workers=args.workers > 0)
    steps = max(1, args.samples // args.batch)
    opt = torch.optim.AdamW(net.parameters(), lr=args.lr, weight_decay=1e-4)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=args.lr, total_steps=steps,
                                                pct_start=0.05)
    losses = []
    t_train = time.time()
    for step, (x, heat, size_map, size_mask, weight) in enumerate(loader):
        if step >= steps:
            break
        y = net(x)
        loss_heat = focal_loss(y[:, 0], heat, weight)
        loss_size = (F.l1_loss(y[:, 1], size_map, reduction="none") * size_mask).sum() / \
            size_mask.sum().clamp(min=1.0)
        loss = loss_heat + 0.1 * loss_size
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        losses.append(float(loss))
        if (step + 1) % args.log_every == 0 or step + 1 == steps:
            rate = (step + 1) * args.batch / (time.time() - t_train)
            print(f"step {step + 1}/{steps} loss {np.mean(losses[-args.log_every:]):.4f} "
                  f"({rate:.0f} samples/s)", flush=True)
    train_s = time.time() - t_train

    window = max(1, min(20, len(losses) // 4))
    first, last = float(np.mean(losses[:window])), float(np.mean(losses[-window:]))
    heldout = evaluate(net, real_heldout.frames) if len(real_heldout) else {}
    per_clip = {}
    for clip in sorted({f.origin.split(":")[0] for f in real_heldout.frames}):
        frames = [f for f in real_heldout.frames if f.origin.startswith(clip + ":")]
        per_clip[clip] = {"frames": len(frames),
                          "heads": int(sum(len(f.heads) for f in frames)),
                          "points": evaluate(net, frames)}
    deployed, ops = export(net, args.out)
    report = {
        "model": os.path.relpath(args.out),
        "format": "throng-head-cnn",
        "version": 1,
        "input": {"channels": "BGR", "scale": "x / 255 - 0.5", "pad_multiple": model.PAD_MULTIPLE,
                  "padding": "replicate the last row and column"},
        "output": {"stride": model.STRIDE, "channels": ["heat (sigmoid)", "log2 head diameter px"],
                   "cell_centre": "stride * i + (stride - 1) / 2"},
        "parameters": sum(p.numel() for p in deployed.parameters()),
        "gmac_640x368": model.macs(deployed.net, 368, 640) / 1e9,
        "onnx_operators": ops,
        "onnx_bytes": os.path.getsize(args.out),
        "seed": args.seed,
        "threads": args.threads,
        "samples_seen": steps * args.batch,
        "crop": args.crop,
        "train_seconds": round(train_s),
        "data": {"synthetic_dirs": [os.path.relpath(d) for d in args.synthetic],
                 "synthetic_frames": len(synthetic),
                 "real_manifest": os.path.relpath(args.real) if args.real else None,
                 "real_train_frames": len(real_train), "real_heldout_frames": len(real_heldout),
                 "real_share": args.real_share},
        "loss": {"first": first, "last": last},
        "heldout_points": heldout,
        "heldout_by_clip": per_clip,
        "command": " ".join(["train.py"] + argv),
    }
    if args.reference_input:
        image = cv2.imread(args.reference_input, cv2.IMREAD_COLOR)
        if image is None:
            raise SystemExit(f"cannot read {args.reference_input}")
        with torch.no_grad():
            out = deployed(torch.from_numpy(data.to_input(image)))[0].numpy()
        report["reference"] = {"input": os.path.relpath(args.reference_input,
                                                        os.path.dirname(os.path.abspath(args.out))),
                               "shape": list(out.shape),
                               "output": [round(float(v), 7) for v in out.reshape(-1)]}
    report_path = args.report or os.path.splitext(args.out)[0] + ".report.json"
    with open(report_path, "w") as f:
        json.dump(report, f, indent=2, sort_keys=True)
        f.write("\n")
    print(f"loss {first:.4f} -> {last:.4f}; wrote {args.out} ({report['onnx_bytes']} bytes) and "
          f"{report_path} in {time.time() - t0:.0f} s", flush=True)
    for t, s in heldout.items():
        print(f"held out, threshold {t}: precision {s['precision']:.3f} recall {s['recall']:.3f} "
              f"F1 {s['f1']:.3f}")
    if args.check_loss_falls and not last < first:
        print(f"the loss did not fall: {first:.4f} -> {last:.4f}", file=sys.stderr)
        return 3
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
