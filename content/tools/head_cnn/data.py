"""Training samples for the head-centre network: frames with head points, cut into fixed-size
crops at a random scale, with photometric changes a real camera makes, and the targets the
network is trained on (a heat map of head centres and each head's size, on the output grid).

Two kinds of frames:
- synthetic: the project's renderer exported by throng-export-synthetic (images/ plus heads.csv
  and frames.csv), every head's diameter known;
- real: hand-labelled frames of real clips (content/eval), listed in a manifest (real.json)
  with each clip's typical head diameter in pixels, measured by eye; doubtful heads are
  neither positives nor negatives.
"""
import csv
import json
import math
import os
from dataclasses import dataclass, field

import cv2
import numpy as np

from model import STRIDE


@dataclass
class Frame:
    image: np.ndarray  # H x W x 3 BGR uint8
    heads: np.ndarray  # N x 3: x, y, diameter px (diameter <= 0: unknown)
    doubtful: np.ndarray  # M x 2: x, y of heads that count neither way
    head_px: float  # the frame's typical head diameter, for choosing the scale
    origin: str = ""


@dataclass
class Dataset:
    frames: list = field(default_factory=list)

    def __len__(self):
        return len(self.frames)


def load_synthetic(directory, limit=None):
    frames = {}
    with open(os.path.join(directory, "frames.csv")) as f:
        for row in csv.DictReader(f):
            frames[row["image"]] = ([], [])
    with open(os.path.join(directory, "heads.csv")) as f:
        for row in csv.DictReader(f):
            entry = frames.setdefault(row["image"], ([], []))
            point = (float(row["x"]), float(row["y"]), float(row["diameter_px"]))
            (entry[0] if row["visible"] == "1" else entry[1]).append(point)
    out = Dataset()
    for name in sorted(frames)[:limit]:
        heads, hidden = frames[name]
        image = cv2.imread(os.path.join(directory, name), cv2.IMREAD_COLOR)
        if image is None:
            raise SystemExit(f"cannot read {os.path.join(directory, name)}")
        sizes = [h[2] for h in heads + hidden if h[2] > 0]
        head_px = float(np.median(sizes)) if sizes else 0.0
        out.frames.append(
            Frame(image, np.array(heads, np.float32).reshape(-1, 3),
                  np.array([h[:2] for h in hidden], np.float32).reshape(-1, 2), head_px, name))
    return out


def read_labels(path):
    by_frame = {}
    with open(path) as f:
        for row in csv.DictReader(f):
            by_frame.setdefault(int(row["frame"]), []).append(
                (float(row["x"]), float(row["y"]), row["certain"] == "1"))
    return by_frame


def read_video_frames(source, wanted):
    """Frames `wanted` (0-based, decode order) of a video file or a printf image pattern."""
    out = {}
    if "%" in source:
        for n in wanted:
            image = cv2.imread(source % (n + 1), cv2.IMREAD_COLOR)
            if image is None:
                raise SystemExit(f"cannot read {source % (n + 1)}")
            out[n] = image
        return out
    cap = cv2.VideoCapture(source)
    if not cap.isOpened():
        raise SystemExit(f"cannot open {source}")
    last = max(wanted)
    n = 0
    while n <= last:
        ok, image = cap.read()
        if not ok:
            raise SystemExit(f"{source} ends at frame {n}, labels go to {last}")
        if n in wanted:
            out[n] = image
        n += 1
    return out


def split_labelled_frames(frames):
    """The first two thirds of a clip's labelled frames train; the last third validates (its
    neighbours would leak into training otherwise)."""
    frames = sorted(frames)
    cut = (2 * len(frames)) // 3
    return frames[:cut], frames[cut:]


def load_real(manifest, data_root, part):
    """part: "train" or "heldout". Clips whose footage is absent are skipped with a note."""
    with open(manifest) as f:
        clips = json.load(f)["clips"]
    eval_dir = os.path.join(os.path.dirname(os.path.abspath(manifest)), "..", "..", "eval")
    out = Dataset()
    for clip in clips:
        source = os.path.join(data_root, clip["source"])
        probe = source % 1 if "%" in source else source
        if not os.path.exists(probe):
            print(f"real: {probe} is absent, {clip['name']} left out")
            continue
        labels = read_labels(os.path.join(eval_dir, clip["labels"]))
        train, heldout = split_labelled_frames(labels)
        wanted = train if part == "train" else heldout
        images = read_video_frames(source, set(wanted))
        for n in wanted:
            certain = [(x, y, -1.0) for x, y, c in labels[n] if c]
            doubtful = [(x, y) for x, y, c in labels[n] if not c]
            out.frames.append(
                Frame(images[n], np.array(certain, np.float32).reshape(-1, 3),
                      np.array(doubtful, np.float32).reshape(-1, 2), float(clip["head_px"]),
                      f"{clip['name']}:{n}"))
    return out


@dataclass
class Augment:
    crop: int = 192
    head_px_min: float = 4.0  # a head's diameter at the network's input, log-uniform
    head_px_max: float = 24.0
    photometric: bool = True


def gaussian_targets(points, doubtful, size, crop):
    """Heat map, size map, size mask and loss weight on the crop's output grid. A head is a
    Gaussian around its cell whose spread grows with the head (CenterNet's size-adaptive radius,
    Zhou et al. 2019, Sec. 3); its own cell is exactly 1, what the focal loss counts as a
    positive."""
    g = crop // STRIDE
    heat = np.zeros((g, g), np.float32)
    size_map = np.zeros((g, g), np.float32)
    size_mask = np.zeros((g, g), np.float32)
    weight = np.ones((g, g), np.float32)
    ys, xs = np.mgrid[0:g, 0:g].astype(np.float32)
    for x, y, d in points:
        cx, cy = (x - (STRIDE - 1) / 2) / STRIDE, (y - (STRIDE - 1) / 2) / STRIDE
        sigma = max(0.7, (d if d > 0 else size) / STRIDE / 3.0)
        heat = np.maximum(heat, np.exp(-((xs - cx)**2 + (ys - cy)**2) / (2 * sigma * sigma)))
        ix, iy = int(round(cx)), int(round(cy))
        if 0 <= ix < g and 0 <= iy < g:
            heat[iy, ix] = 1.0
            if d > 0:
                size_map[iy, ix] = math.log2(d)
                size_mask[iy, ix] = 1.0
    for x, y in doubtful:
        cx, cy = (x - (STRIDE - 1) / 2) / STRIDE, (y - (STRIDE - 1) / 2) / STRIDE
        weight[(xs - cx)**2 + (ys - cy)**2 <= (size / STRIDE)**2 + 1.0] = 0.0
    return heat, size_map, size_mask, weight


def photometric(image, rng):
    img = image.astype(np.float32)
    if rng.random() < 0.15:
        grey = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY).astype(np.float32)
        img = np.repeat(grey[:, :, None], 3, axis=2)
    gain = rng.uniform(0.6, 1.4)
    cast = rng.uniform(0.88, 1.12, size=3).astype(np.float32)
    img = img * gain * cast + rng.uniform(-20, 20)
    if rng.random() < 0.5:
        gamma = rng.uniform(0.7, 1.4)
        img = 255.0 * np.power(np.clip(img, 0, 255) / 255.0, gamma)
    if rng.random() < 0.3:
        img = cv2.GaussianBlur(img, (0, 0), rng.uniform(0.4, 1.3))
    if rng.random() < 0.6:
        img = img + rng.normal(0, rng.uniform(1, 7), img.shape).astype(np.float32)
    img = np.clip(img, 0, 255).astype(np.uint8)
    if rng.random() < 0.4:
        ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, int(rng.uniform(30, 90))])
        img = cv2.imdecode(buf, cv2.IMREAD_COLOR)
    return img


def sample(frame, rng, aug):
    """One crop of `frame` at a random scale and place: image (3 x C x C float32, BGR in
    [-0.5, 0.5]) and the targets."""
    c = aug.crop
    target = math.exp(rng.uniform(math.log(aug.head_px_min), math.log(aug.head_px_max)))
    reference = frame.head_px if frame.head_px > 0 else 12.0
    scale = float(np.clip(target / reference, 0.1, 3.0))
    h, w = frame.image.shape[:2]
    # Favour crops on people: half the time centred near a head, else anywhere.
    if len(frame.heads) and rng.random() < 0.5:
        hx, hy = frame.heads[rng.integers(len(frame.heads)), :2]
        cx = hx + rng.uniform(-0.4, 0.4) * c / scale
        cy = hy + rng.uniform(-0.4, 0.4) * c / scale
    else:
        cx, cy = rng.uniform(0, w), rng.uniform(0, h)
    flip = rng.random() < 0.5
    flip_v = rng.random() < 0.2
    sx = -scale if flip else scale
    sy = -scale if flip_v else scale
    m = np.array([[sx, 0, c / 2 - sx * cx], [0, sy, c / 2 - sy * cy]], np.float32)
    interp = cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR
    image = cv2.warpAffine(frame.image, m, (c, c), flags=interp, borderMode=cv2.BORDER_REFLECT101)
    if aug.photometric:
        image = photometric(image, rng)

    def move(p):
        return (m[0, 0] * p[0] + m[0, 2], m[1, 1] * p[1] + m[1, 2])

    points = []
    for x, y, d in frame.heads:
        px, py = move((x, y))
        if -2 <= px < c + 2 and -2 <= py < c + 2:
            points.append((px, py, d * scale if d > 0 else -1.0))
    doubtful = [move(p) for p in frame.doubtful]
    heat, size_map, size_mask, weight = gaussian_targets(points, doubtful, reference * scale, c)
    x = image.transpose(2, 0, 1).astype(np.float32) / 255.0 - 0.5
    return x, heat, size_map, size_mask, weight


def to_input(image):
    """A whole BGR frame as the network's input, sides padded up to PAD_MULTIPLE."""
    from model import PAD_MULTIPLE
    h, w = image.shape[:2]
    ph = (h + PAD_MULTIPLE - 1) // PAD_MULTIPLE * PAD_MULTIPLE
    pw = (w + PAD_MULTIPLE - 1) // PAD_MULTIPLE * PAD_MULTIPLE
    padded = cv2.copyMakeBorder(image, 0, ph - h, 0, pw - w, cv2.BORDER_REPLICATE)
    return padded.transpose(2, 0, 1).astype(np.float32)[None] / 255.0 - 0.5
