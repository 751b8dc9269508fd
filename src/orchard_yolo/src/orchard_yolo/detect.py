"""``detect(model, image) -> N x 6``: the detector as pure functions (STYLE.md point 10; ROS-free).

``image`` is an RGB uint8 array (H, W, 3) of any size; the result is float32 rows
``x1, y1, x2, y2, score, class`` in that image's pixels, highest score first. ``model`` is a
Darknet module (the PyTorch reference path), an ``OnnxRunner`` (export.py, the default CPU path)
or anything with ``predict(batch) -> (B, N, 5 + C)``. Every threshold has exactly one default,
the field of ``DetectorConfig``; config/yolo_detector.yaml, the node and the ``evaluate`` command read
the same values (a unit test keeps the YAML equal to this class).

Resizing: the dataset (orchard_sim make_dataset, the paper's section 5) *stretches* each 1280x720
frame to 416x416, so the detector does the same by default (``resize_mode: stretch``) and sees
trees with the proportions it was trained on; ``letterbox`` (aspect kept, grey borders, as
Darknet's detector does) is available for models trained that way, and ``pytorchyolo`` (padded to a
square with black, centred, then nearest-neighbour resized: PyTorch-YOLOv3's ``detect_image``, to
the pixel) for models trained with PyTorch-YOLOv3.
"""
from dataclasses import asdict, dataclass

import cv2
import numpy as np
from orchard_plumbing.params import dataclass_from_dict

from .boxes import postprocess

RESIZE_MODES = ("stretch", "letterbox", "pytorchyolo")
LETTERBOX_GREY = 114


class DetectorConfigError(ValueError):
    pass


@dataclass
class DetectorConfig:
    """Inference settings (paper section 7-8: 416x416 input)."""
    img_size: int = 416             # network input side (px), a multiple of 32
    conf_threshold: float = 0.1     # score = objectness x class score kept as a detection (README: chosen on validation)
    nms_threshold: float = 0.4      # IoU above which a lower-scored box of the same class is suppressed
    max_detections: int = 100       # per image, after NMS
    resize_mode: str = "stretch"    # stretch (as the dataset) | letterbox | pytorchyolo

    def validate(self):
        if not (isinstance(self.img_size, (int, np.integer)) and 32 <= self.img_size <= 4096
                and self.img_size % 32 == 0):
            raise DetectorConfigError("img_size = %r: must be a multiple of 32 in [32, 4096]" % (self.img_size,))
        if not 0.0 <= self.conf_threshold <= 1.0:
            raise DetectorConfigError("conf_threshold = %r: must be in [0, 1]" % self.conf_threshold)
        if not 0.0 < self.nms_threshold <= 1.0:
            raise DetectorConfigError("nms_threshold = %r: must be in (0, 1]" % self.nms_threshold)
        if not (isinstance(self.max_detections, (int, np.integer)) and self.max_detections >= 1):
            raise DetectorConfigError("max_detections = %r: must be an integer >= 1" % (self.max_detections,))
        if self.resize_mode not in RESIZE_MODES:
            raise DetectorConfigError("resize_mode = %r: one of %s" % (self.resize_mode, ", ".join(RESIZE_MODES)))
        return self

    @classmethod
    def from_dict(cls, d, prefix="detector/"):
        return dataclass_from_dict(cls, dict(d), prefix).validate()

    def to_dict(self):
        return asdict(self)


@dataclass
class Transform:
    """How an image was mapped to the network input: input = image * scale + pad."""
    scale_x: float
    scale_y: float
    pad_x: float
    pad_y: float
    width: int       # original image size
    height: int


def preprocess(image, img_size, resize_mode="stretch"):
    """(CHW float32 in [0, 1], Transform) of an RGB uint8 image."""
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ValueError("image must be RGB uint8 (H, W, 3), got %s %s" % (image.dtype, image.shape))
    h, w = image.shape[:2]
    if h < 1 or w < 1:
        raise ValueError("empty image %dx%d" % (w, h))
    if resize_mode == "stretch":
        sx, sy = img_size / float(w), img_size / float(h)
        out = image if (w, h) == (img_size, img_size) else cv2.resize(
            image, (img_size, img_size), interpolation=cv2.INTER_AREA if w > img_size else cv2.INTER_LINEAR)
        tr = Transform(sx, sy, 0.0, 0.0, w, h)
    elif resize_mode == "letterbox":
        s = min(img_size / float(w), img_size / float(h))
        nw, nh = max(1, int(round(w * s))), max(1, int(round(h * s)))
        resized = cv2.resize(image, (nw, nh), interpolation=cv2.INTER_AREA if s < 1 else cv2.INTER_LINEAR)
        out = np.full((img_size, img_size, 3), LETTERBOX_GREY, dtype=np.uint8)
        px, py = (img_size - nw) // 2, (img_size - nh) // 2
        out[py:py + nh, px:px + nw] = resized
        tr = Transform(nw / float(w), nh / float(h), float(px), float(py), w, h)
    elif resize_mode == "pytorchyolo":
        out, tr = _pad_square_nearest(image, img_size)
    else:
        raise ValueError("resize_mode %r: one of %s" % (resize_mode, ", ".join(RESIZE_MODES)))
    chw = np.ascontiguousarray(out.transpose(2, 0, 1), dtype=np.float32) / 255.0
    return chw, tr


def _nearest_indices(n_in, n_out):
    """PyTorch's ``interpolate(mode="nearest")`` source indices: floor(i * in / out) in float32."""
    if n_in == n_out:
        return np.arange(n_out)
    scale = np.float32(n_in) / np.float32(n_out)
    return np.minimum(np.floor(np.arange(n_out, dtype=np.float32) * scale).astype(np.int64), n_in - 1)


def _pad_square_nearest(image, img_size):
    """PyTorch-YOLOv3's input: black borders to a square (imgaug's PadToAspectRatio, centred: the
    smaller half before), then nearest-neighbour to img_size."""
    h, w = image.shape[:2]
    side = max(w, h)
    top, left = (side - h) // 2, (side - w) // 2
    square = np.zeros((side, side, 3), dtype=np.uint8)
    square[top:top + h, left:left + w] = image
    idx = _nearest_indices(side, img_size)
    s = img_size / float(side)
    return square[idx][:, idx], Transform(s, s, left * s, top * s, w, h)


def unmap_boxes(det, tr):
    """Detections in network-input pixels -> original image pixels, clipped to the image."""
    det = det.copy()
    det[:, [0, 2]] = (det[:, [0, 2]] - tr.pad_x) / tr.scale_x
    det[:, [1, 3]] = (det[:, [1, 3]] - tr.pad_y) / tr.scale_y
    det[:, [0, 2]] = np.clip(det[:, [0, 2]], 0, tr.width)
    det[:, [1, 3]] = np.clip(det[:, [1, 3]], 0, tr.height)
    keep = (det[:, 2] > det[:, 0]) & (det[:, 3] > det[:, 1])
    return det[keep]


class TorchRunner:
    """The PyTorch reference path: a Darknet module in eval mode, no autograd."""
    runtime = "torch"

    def __init__(self, model, threads=None):
        import torch
        self.torch = torch
        self.model = model.eval()
        if threads:
            torch.set_num_threads(int(threads))

    def predict(self, batch):
        with self.torch.inference_mode():
            return self.model(self.torch.from_numpy(np.ascontiguousarray(batch, dtype=np.float32))).numpy()


def as_runner(model):
    """A runner with predict(batch) for a Darknet module or an existing runner."""
    if hasattr(model, "predict"):
        return model
    return TorchRunner(model)


def detect_batch(model, images, config=None):
    """[N x 6] of each image (all sizes allowed); one network call for the whole batch."""
    config = (config or DetectorConfig()).validate()
    runner = as_runner(model)
    if not len(images):
        return []
    pre = [preprocess(im, config.img_size, config.resize_mode) for im in images]
    pred = runner.predict(np.stack([p[0] for p in pre]))
    out = []
    for k, (_, tr) in enumerate(pre):
        det = postprocess(pred[k], config.conf_threshold, config.nms_threshold, config.max_detections)
        out.append(unmap_boxes(det, tr))
    return out


def detect(model, image, config=None):
    """N x 6 float32 ``x1, y1, x2, y2, score, class`` of one RGB uint8 image (its pixels)."""
    return detect_batch(model, [image], config)[0]
