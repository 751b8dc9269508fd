"""Detection metrics: matching at an IoU threshold, precision, recall, AP (paper section 8; ROS-free).

Matching (per image, as PyTorch-YOLOv3 and the VOC / COCO tools): detections in descending score
order; each is a true positive when its best-IoU ground-truth box that is not yet matched has
IoU >= the threshold, otherwise a false positive; unmatched ground truth are false negatives.
Precision = TP / (TP + FP), recall = TP / (TP + FN) (the paper's eq. 2 and 3), counted over the
detections at or above the operating confidence threshold. AP is the all-point interpolated area
under the precision-recall curve of all detections ranked by score (VOC 2010+ / PyTorch-YOLOv3
``compute_ap``): precision made monotone from the right, summed over the recall steps.
"""
import numpy as np

from .boxes import box_iou

IOU_THRESHOLDS = (0.25, 0.50, 0.75)   # the paper's table 1


def match_image(det, gt, iou_threshold):
    """True-positive flags (len(det),) for one image's detections (N x >=5, score in column 4)
    against its ground-truth xyxy boxes (M, 4)."""
    det = np.asarray(det, dtype=np.float64)
    det = det.reshape(0, 6) if det.size == 0 else np.atleast_2d(det)
    gt = np.asarray(gt, dtype=np.float64).reshape(-1, 4)
    tp = np.zeros(len(det), dtype=bool)
    if not len(det) or not len(gt):
        return tp
    order = np.argsort(-det[:, 4], kind="stable")
    iou = box_iou(det[:, :4], gt)
    used = np.zeros(len(gt), dtype=bool)
    for i in order:
        cand = np.where(~used, iou[i], -1.0)
        j = int(np.argmax(cand))
        if cand[j] >= iou_threshold:
            tp[i] = True
            used[j] = True
    return tp


def average_precision(recall, precision):
    """All-point interpolated AP of a precision-recall curve (recall ascending)."""
    mrec = np.concatenate(([0.0], np.asarray(recall, dtype=np.float64), [1.0]))
    mpre = np.concatenate(([1.0], np.asarray(precision, dtype=np.float64), [0.0]))
    mpre = np.maximum.accumulate(mpre[::-1])[::-1]
    i = np.where(mrec[1:] != mrec[:-1])[0]
    return float(np.sum((mrec[i + 1] - mrec[i]) * mpre[i + 1]))


def pr_curve(scores, tp, n_gt):
    """(recall, precision, scores) along detections ranked by descending score."""
    order = np.argsort(-np.asarray(scores), kind="stable")
    tp = np.asarray(tp, dtype=np.float64)[order]
    ctp, cfp = np.cumsum(tp), np.cumsum(1.0 - tp)
    recall = ctp / max(n_gt, 1)
    precision = ctp / np.maximum(ctp + cfp, 1e-12)
    return recall, precision, np.asarray(scores)[order]


def evaluate_detections(detections, ground_truth, conf_threshold, iou_thresholds=IOU_THRESHOLDS):
    """Precision, recall and AP per IoU threshold over a set of images.

    detections: list of (N_i, 6) arrays ``x1 y1 x2 y2 score class`` (all scores kept for AP);
    ground_truth: list of (M_i, 4) xyxy arrays (one class). Precision / recall count the
    detections with score >= conf_threshold. Returns {"iou_0.50": {precision, recall, ap, tp, fp,
    fn, ...}, ...} (precision is None when nothing was detected, recall None without ground truth).
    """
    n_gt = int(sum(len(g) for g in ground_truth))
    scores = np.concatenate([np.asarray(d, dtype=np.float64).reshape(-1, 6)[:, 4] for d in detections]) \
        if detections else np.zeros(0)
    out = {}
    for thr in iou_thresholds:
        tp = np.concatenate([match_image(np.asarray(d).reshape(-1, 6), g, thr) for d, g in
                             zip(detections, ground_truth)]) if detections else np.zeros(0, dtype=bool)
        rec, prec, _ = pr_curve(scores, tp, n_gt)
        ap = average_precision(rec, prec) if n_gt else None
        # Operating point: re-match with only the detections above the confidence threshold (a
        # lower-scored duplicate must not take a ground truth a kept box would have matched).
        tp_op = np.concatenate([match_image(_above(d, conf_threshold), g, thr) for d, g in
                                zip(detections, ground_truth)]) if detections else np.zeros(0, dtype=bool)
        n_tp, n_det = int(tp_op.sum()), int(len(tp_op))
        out["iou_%.2f" % thr] = dict(
            iou=thr, precision=(n_tp / n_det) if n_det else None, recall=(n_tp / n_gt) if n_gt else None,
            ap=ap, tp=n_tp, fp=n_det - n_tp, fn=n_gt - n_tp, detections=n_det, ground_truth=n_gt)
    return out


def _above(d, conf):
    d = np.asarray(d, dtype=np.float64).reshape(-1, 6)
    return d[d[:, 4] >= conf]


def best_f1_threshold(detections, ground_truth, iou_threshold=0.5):
    """(score threshold, F1) that maximises F1 at one IoU (a diagnostic, not a default)."""
    n_gt = int(sum(len(g) for g in ground_truth))
    if not detections or not n_gt:
        return None, None
    scores = np.concatenate([np.asarray(d).reshape(-1, 6)[:, 4] for d in detections])
    tp = np.concatenate([match_image(np.asarray(d).reshape(-1, 6), g, iou_threshold)
                         for d, g in zip(detections, ground_truth)])
    if not len(scores):
        return None, None
    rec, prec, s = pr_curve(scores, tp, n_gt)
    f1 = 2 * prec * rec / np.maximum(prec + rec, 1e-12)
    k = int(np.argmax(f1))
    return float(s[k]), float(f1[k])
