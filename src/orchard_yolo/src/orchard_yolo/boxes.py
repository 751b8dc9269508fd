"""Box geometry and non-maximum suppression on NumPy arrays (ROS-free, no torch).

Boxes are ``x1, y1, x2, y2`` in pixel-edge coordinates unless named ``xywh`` (centre, size).
"""
import numpy as np


def xywh_to_xyxy(b):
    b = np.asarray(b, dtype=np.float64)
    out = np.empty_like(b)
    out[..., 0] = b[..., 0] - b[..., 2] / 2.0
    out[..., 1] = b[..., 1] - b[..., 3] / 2.0
    out[..., 2] = b[..., 0] + b[..., 2] / 2.0
    out[..., 3] = b[..., 1] + b[..., 3] / 2.0
    return out


def xyxy_to_xywh(b):
    b = np.asarray(b, dtype=np.float64)
    out = np.empty_like(b)
    out[..., 0] = (b[..., 0] + b[..., 2]) / 2.0
    out[..., 1] = (b[..., 1] + b[..., 3]) / 2.0
    out[..., 2] = b[..., 2] - b[..., 0]
    out[..., 3] = b[..., 3] - b[..., 1]
    return out


def box_area(b):
    b = np.asarray(b, dtype=np.float64)
    return np.clip(b[..., 2] - b[..., 0], 0, None) * np.clip(b[..., 3] - b[..., 1], 0, None)


def box_iou(a, b):
    """(N, M) intersection over union of xyxy boxes a (N, 4) and b (M, 4); 0 where a union is empty."""
    a = np.asarray(a, dtype=np.float64).reshape(-1, 4)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 4)
    lt = np.maximum(a[:, None, :2], b[None, :, :2])
    rb = np.minimum(a[:, None, 2:], b[None, :, 2:])
    wh = np.clip(rb - lt, 0, None)
    inter = wh[..., 0] * wh[..., 1]
    union = box_area(a)[:, None] + box_area(b)[None, :] - inter
    with np.errstate(invalid="ignore", divide="ignore"):
        iou = np.where(union > 0, inter / union, 0.0)
    return iou


def nms(boxes, scores, iou_threshold):
    """Indices kept by greedy NMS (highest score first; a box is dropped when its IoU with a kept
    box is above iou_threshold), in descending score order."""
    boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    scores = np.asarray(scores, dtype=np.float64).reshape(-1)
    order = np.argsort(-scores, kind="stable")
    keep = []
    while order.size:
        i = order[0]
        keep.append(int(i))
        if order.size == 1:
            break
        iou = box_iou(boxes[i:i + 1], boxes[order[1:]])[0]
        order = order[1:][iou <= iou_threshold]
    return np.array(keep, dtype=np.int64)


MAX_NMS_CANDIDATES = 3000   # highest-scored boxes that enter NMS (bounds its cost on an untrained model)


def postprocess(pred, conf_threshold, nms_threshold, max_detections):
    """Decoded predictions (N, 5 + C) ``cx, cy, w, h, obj, cls...`` -> (K, 6) ``x1, y1, x2, y2,
    score, class`` after the confidence threshold (score = objectness x class score, as
    PyTorch-YOLOv3) and per-class NMS, highest score first, at most max_detections."""
    pred = np.asarray(pred, dtype=np.float32)
    if pred.ndim != 2 or pred.shape[1] < 6:
        raise ValueError("predictions must be (N, 5 + classes), got %s" % (pred.shape,))
    cls_scores = pred[:, 5:] * pred[:, 4:5]
    cls = np.argmax(cls_scores, axis=1)
    score = cls_scores[np.arange(len(pred)), cls]
    ok = (score >= conf_threshold) & np.all(np.isfinite(pred[:, :4]), axis=1)
    if not np.any(ok):
        return np.zeros((0, 6), dtype=np.float32)
    idx = np.nonzero(ok)[0]
    if len(idx) > MAX_NMS_CANDIDATES:
        idx = idx[np.argsort(-score[idx], kind="stable")[:MAX_NMS_CANDIDATES]]
    boxes = xywh_to_xyxy(pred[idx, :4])
    score, cls = score[idx], cls[idx]
    # Per-class NMS in one pass: boxes of different classes are moved apart.
    offset = cls[:, None] * (np.abs(boxes).max() + 1.0)
    keep = nms(boxes + offset, score, nms_threshold)[:max_detections]
    return np.concatenate([boxes[keep], score[keep, None], cls[keep, None]], axis=1).astype(np.float32)
