#!/usr/bin/env python3
"""Head points from MOTChallenge ground-truth boxes (the PETS 2009 S3-MF1 file), in the label
format of content/eval/: `frame,x,y,certain`, frame 0-based (MOT frame 1 = frame 0), the head at
the box's top centre a tenth of the box's height down. Boxes cut by the image border whose top
is not inside the image are left out; boxes whose head point lies within `--margin` pixels of the
border are marked doubtful.

usage: pets_head_points.py gt.txt --size 768x576 [--every N] > pets2009-s3mf1.csv
"""
import argparse
import sys


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("gt")
    ap.add_argument("--size", default="768x576")
    ap.add_argument("--every", type=int, default=1, help="keep every N-th frame")
    ap.add_argument("--margin", type=float, default=4.0)
    a = ap.parse_args()
    w, h = (int(v) for v in a.size.split("x"))
    rows = []
    with open(a.gt) as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            if not line:
                continue
            v = line.split(",")
            if len(v) < 6:
                sys.exit(f"{a.gt}:{n}: expected at least 6 fields")
            frame = int(float(v[0])) - 1
            x, y, bw, bh = (float(t) for t in v[2:6])
            if frame % a.every:
                continue
            hx, hy = x + bw / 2, y + bh / 10
            if not (0 <= hx < w and 0 <= hy < h) or y < 0:
                continue
            edge = min(hx, hy, w - 1 - hx, h - 1 - hy) < a.margin
            rows.append((frame, round(hx, 1), round(hy, 1), 0 if edge else 1))
    rows.sort()
    print("frame,x,y,certain")
    for r in rows:
        print(",".join(str(t) for t in r))


if __name__ == "__main__":
    main()
