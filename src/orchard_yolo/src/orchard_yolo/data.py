"""YOLO-format datasets and training augmentation (ROS-free).

Reads what ``rosrun orchard_sim make_dataset`` writes (and any Darknet / PyTorch-YOLOv3 dataset):
a list file of image paths (``train.txt``; relative paths are relative to the list's folder), the
label of ``.../images/NAME.jpg`` in ``.../labels/NAME.txt`` with one ``class cx cy w h`` line per
box, normalised; an empty or missing label file is a negative image. A dataset folder can be given
instead of a list: ``DIR`` + split means ``DIR/SPLIT.txt``.

Augmentation (training only; ``Augment`` fields, paper section 8.1 uses PyTorch-YOLOv3's):
random scale and translation (affine, grey fill), HSV jitter, horizontal flip. Boxes that leave
the image are clipped; a box that keeps less than ``min_box_keep`` of its area or gets thinner
than 2 px is dropped.
"""
import math
import os
from dataclasses import dataclass

import cv2
import numpy as np

IMAGE_EXTS = (".jpg", ".jpeg", ".png", ".bmp")
FILL = 114


class DatasetError(ValueError):
    pass


@dataclass
class Augment:
    """Training augmentation; 0 switches a transform off."""
    flip_lr: float = 0.5        # probability of a horizontal flip
    hsv_h: float = 0.015        # hue gain (fraction of the hue circle)
    hsv_s: float = 0.5          # saturation gain
    hsv_v: float = 0.4          # value (exposure) gain
    scale: float = 0.25         # scale drawn from [1 - scale, 1 + scale]
    translate: float = 0.1      # shift up to this fraction of the image side
    min_box_keep: float = 0.25  # a clipped box keeping less of its area than this is dropped


def list_file(data, split):
    """Path of the image list of a split: data is a list file itself or a dataset folder."""
    if os.path.isdir(data):
        path = os.path.join(data, split + ".txt")
    elif data.endswith(".data"):
        path = _darknet_data_entry(data, split)
    else:
        path = data
    if not os.path.exists(path):
        raise DatasetError("no image list %s for split %r (is %s a make_dataset folder? see "
                           "`rosrun orchard_sim make_dataset --check DIR`)" % (path, split, data))
    return path


def _darknet_data_entry(data_file, split):
    key = "valid" if split == "valid" else split
    with open(data_file) as f:
        for line in f:
            if "=" in line:
                k, v = (s.strip() for s in line.split("=", 1))
                if k == key:
                    return v
    raise DatasetError("%s has no %s= entry" % (data_file, key))


def read_image_list(path):
    folder = os.path.dirname(os.path.abspath(path))
    with open(path) as f:
        items = [line.strip() for line in f if line.strip() and not line.startswith("#")]
    return [p if os.path.isabs(p) else os.path.join(folder, p) for p in items]


def label_path(image_path):
    """Darknet's rule: the last 'images' folder becomes 'labels', the extension '.txt'."""
    head, name = os.path.split(image_path)
    parts = head.split(os.sep)
    for k in range(len(parts) - 1, -1, -1):
        if parts[k] == "images":
            parts[k] = "labels"
            break
    return os.path.join(os.sep.join(parts), os.path.splitext(name)[0] + ".txt")


def read_labels(path):
    """(n, 5) float32 ``class cx cy w h`` of a label file; (0, 5) for a negative / missing file.
    Refuses (DatasetError, file and line named) a line that is not a class index >= 0 and four
    finite coordinates normalised to [0, 1] with a positive width and height."""
    if not os.path.exists(path):
        return np.zeros((0, 5), dtype=np.float32)
    rows = []
    try:
        with open(path, encoding="utf-8") as f:
            lines = f.read().splitlines()
    except UnicodeDecodeError as exc:
        raise DatasetError("%s: not a text label file (byte %d is not UTF-8)" % (path, exc.start)) from None
    for lineno, line in enumerate(lines, 1):
        if line.strip():
            rows.append(_label_row(path, lineno, line))
    return np.array(rows, dtype=np.float32).reshape(-1, 5)


def _label_row(path, lineno, line):
    where = "%s:%d" % (path, lineno)
    v = line.split()
    try:
        values = [float(x) for x in v]
    except ValueError:
        values = None
    if values is None or len(values) != 5:
        raise DatasetError("%s: expected 'class cx cy w h', got %r" % (where, line.strip()[:80]))
    if not all(math.isfinite(x) for x in values) or values[0] < 0 or values[0] != int(values[0]):
        raise DatasetError("%s: the class must be an index >= 0 and the coordinates finite, got %r"
                           % (where, line.strip()[:80]))
    if any(x < -1e-3 or x > 1 + 1e-3 for x in values[1:]) or values[3] <= 0 or values[4] <= 0:
        raise DatasetError("%s: coordinates must be normalised to [0, 1] with a positive width and height, "
                           "got %r" % (where, line.strip()[:80]))
    return values


def load_image_rgb(path, img_size=None):
    """RGB uint8 image, stretched to img_size x img_size when given (as the dataset and detector)."""
    bgr = cv2.imread(path, cv2.IMREAD_COLOR)
    if bgr is None:
        raise DatasetError("%s: not a readable image" % path)
    rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
    if img_size and rgb.shape[:2] != (img_size, img_size):
        rgb = cv2.resize(rgb, (img_size, img_size), interpolation=cv2.INTER_AREA)
    return rgb


def hsv_jitter(img, rng, h_gain, s_gain, v_gain):
    if not (h_gain or s_gain or v_gain):
        return img
    r = rng.uniform(-1, 1, 3) * [h_gain, s_gain, v_gain] + 1
    hue, sat, val = cv2.split(cv2.cvtColor(img, cv2.COLOR_RGB2HSV))
    x = np.arange(256, dtype=np.float32)
    lut_h = ((x * r[0]) % 180).astype(np.uint8)
    lut_s = np.clip(x * r[1], 0, 255).astype(np.uint8)
    lut_v = np.clip(x * r[2], 0, 255).astype(np.uint8)
    hsv = cv2.merge((cv2.LUT(hue, lut_h), cv2.LUT(sat, lut_s), cv2.LUT(val, lut_v)))
    return cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)


def random_affine(img, boxes_px, rng, scale, translate, min_keep):
    """Scale about the centre and translate; boxes_px (n, 4) xyxy pixels -> (kept boxes, kept mask)."""
    h, w = img.shape[:2]
    s = rng.uniform(1 - scale, 1 + scale) if scale else 1.0
    tx = rng.uniform(-translate, translate) * w if translate else 0.0
    ty = rng.uniform(-translate, translate) * h if translate else 0.0
    M = np.array([[s, 0, (1 - s) * w / 2 + tx], [0, s, (1 - s) * h / 2 + ty]], dtype=np.float64)
    if s == 1.0 and tx == 0.0 and ty == 0.0:
        return img, boxes_px, np.ones(len(boxes_px), dtype=bool)
    out = cv2.warpAffine(img, M, (w, h), flags=cv2.INTER_LINEAR, borderValue=(FILL, FILL, FILL))
    if not len(boxes_px):
        return out, boxes_px, np.zeros(0, dtype=bool)
    b = boxes_px * s
    b[:, [0, 2]] += M[0, 2]
    b[:, [1, 3]] += M[1, 2]
    area0 = np.clip(b[:, 2] - b[:, 0], 0, None) * np.clip(b[:, 3] - b[:, 1], 0, None)
    b[:, [0, 2]] = np.clip(b[:, [0, 2]], 0, w)
    b[:, [1, 3]] = np.clip(b[:, [1, 3]], 0, h)
    bw, bh = b[:, 2] - b[:, 0], b[:, 3] - b[:, 1]
    keep = (bw > 2) & (bh > 2) & (bw * bh >= min_keep * np.maximum(area0, 1e-9))
    return out, b[keep], keep


class YoloDataset:
    """A split of a YOLO dataset as a torch-compatible map-style dataset.

    Item: (CHW float32 image in [0, 1], (n, 5) float32 labels ``class cx cy w h``, image path).
    """

    def __init__(self, data, split, img_size=416, augment=None, seed=0, limit=None):
        self.list_path = list_file(data, split)
        self.images = read_image_list(self.list_path)
        if limit:
            self.images = self.images[:int(limit)]
        if not self.images:
            raise DatasetError("%s lists no images" % self.list_path)
        self.img_size = int(img_size) if img_size else None
        self.augment = augment
        self.seed = int(seed)
        self.epoch = 0
        self.labels = [read_labels(label_path(p)) for p in self.images]

    def __len__(self):
        return len(self.images)

    def set_epoch(self, epoch):
        """Augmentation draws depend on (seed, epoch, index) only: a resumed run repeats them."""
        self.epoch = int(epoch)

    def load(self, i):
        """(RGB uint8 image at img_size, labels) without augmentation."""
        return load_image_rgb(self.images[i], self.img_size), self.labels[i].copy()

    def __getitem__(self, i):
        img, lab = self.load(i)
        if self.augment is not None:
            img, lab = self._augment(img, lab, np.random.default_rng([self.seed, self.epoch, i]))
        chw = np.ascontiguousarray(img.transpose(2, 0, 1), dtype=np.float32) / 255.0
        return chw, lab.astype(np.float32), self.images[i]

    def _augment(self, img, lab, rng):
        a = self.augment
        s = self.img_size
        boxes = np.zeros((len(lab), 4))
        if len(lab):
            boxes[:, 0] = (lab[:, 1] - lab[:, 3] / 2) * s
            boxes[:, 1] = (lab[:, 2] - lab[:, 4] / 2) * s
            boxes[:, 2] = (lab[:, 1] + lab[:, 3] / 2) * s
            boxes[:, 3] = (lab[:, 2] + lab[:, 4] / 2) * s
        img, boxes, keep = random_affine(img, boxes, rng, a.scale, a.translate, a.min_box_keep)
        cls = lab[keep, 0] if len(lab) else np.zeros(0)
        img = hsv_jitter(img, rng, a.hsv_h, a.hsv_s, a.hsv_v)
        if a.flip_lr and rng.random() < a.flip_lr:
            img = np.ascontiguousarray(img[:, ::-1])
            if len(boxes):
                boxes[:, [0, 2]] = s - boxes[:, [2, 0]]
        out = np.zeros((len(boxes), 5), dtype=np.float32)
        if len(boxes):
            out[:, 0] = cls
            out[:, 1] = (boxes[:, 0] + boxes[:, 2]) / 2 / s
            out[:, 2] = (boxes[:, 1] + boxes[:, 3]) / 2 / s
            out[:, 3] = (boxes[:, 2] - boxes[:, 0]) / s
            out[:, 4] = (boxes[:, 3] - boxes[:, 1]) / s
        return img, out


def collate(batch):
    """(B, 3, S, S) tensor, (T, 6) targets ``image index, class, cx, cy, w, h``, paths."""
    import torch
    imgs = torch.from_numpy(np.stack([b[0] for b in batch]))
    targets = [np.concatenate([np.full((len(b[1]), 1), k, dtype=np.float32), b[1]], 1)
               for k, b in enumerate(batch)]
    t = torch.from_numpy(np.concatenate(targets, 0)) if targets else torch.zeros(0, 6)
    return imgs, t.reshape(-1, 6), [b[2] for b in batch]
