"""Box decoding, IoU, NMS and AP against hand-computed cases."""
import math

import numpy as np
import pytest
import torch

from orchard_yolo.boxes import box_iou, nms, postprocess, xywh_to_xyxy
from orchard_yolo.metrics import average_precision, evaluate_detections, match_image, pr_curve
from orchard_yolo.model import YoloLayer


def test_iou_hand_computed():
    a = np.array([[0, 0, 2, 2]])
    b = np.array([[1, 1, 3, 3], [0, 0, 2, 2], [5, 5, 6, 6], [0, 0, 1, 2]])
    assert np.allclose(box_iou(a, b), [[1 / 7, 1.0, 0.0, 0.5]])
    assert box_iou(np.zeros((0, 4)), b).shape == (0, 4)
    assert np.allclose(xywh_to_xyxy([[5, 5, 2, 4]]), [[4, 3, 6, 7]])


def test_nms_hand_computed():
    boxes = np.array([[0, 0, 10, 10], [1, 0, 11, 10], [20, 20, 30, 30], [0, 0, 10, 5]])
    scores = np.array([0.9, 0.8, 0.7, 0.6])
    # box 1 overlaps box 0 with IoU 9/11 = 0.82 -> dropped; box 3: IoU 0.5 -> kept at 0.6, dropped at 0.4
    assert nms(boxes, scores, 0.6).tolist() == [0, 2, 3]
    assert nms(boxes, scores, 0.4).tolist() == [0, 2]


def test_yolo_decoding_hand_computed():
    layer = YoloLayer([(10, 20), (30, 40)], num_classes=1)
    x = torch.zeros(1, 2 * 6, 2, 3)                # 2 anchors, grid 2 (y) x 3 (x), input 64 x 96
    x.view(1, 2, 6, 2, 3)[0, 1, 2, 1, 2] = math.log(2.0)   # anchor 1, channel tw, cell (y=1, x=2): w = 2 * 30
    out = layer(x, (64, 96), decode=True)[0]
    assert out.shape == (12, 6)
    # row order: anchor, y, x; all logits 0 -> sigmoid 0.5
    r = out[0]   # anchor 0, cell (0, 0): stride 32 both ways
    assert torch.allclose(r, torch.tensor([16.0, 16.0, 10.0, 20.0, 0.5, 0.5]))
    r = out[6 + 3 + 2]   # anchor 1, y=1, x=2
    assert torch.allclose(r[:4], torch.tensor([(2 + 0.5) * 32, (1 + 0.5) * 32, 60.0, 40.0]))


def test_postprocess_threshold_and_nms():
    pred = np.array([
        [50, 50, 20, 40, 0.9, 1.0],     # score 0.9
        [51, 50, 20, 40, 0.8, 0.9],     # score 0.72, overlaps the first -> suppressed
        [150, 50, 20, 40, 0.6, 0.5],    # score 0.30 < 0.5 -> below threshold
        [150, 150, 30, 30, 0.7, 1.0],   # score 0.7
    ], dtype=np.float32)
    det = postprocess(pred, 0.5, 0.4, 100)
    assert det.shape == (2, 6)
    assert np.allclose(det[0], [40, 30, 60, 70, 0.9, 0])
    assert np.allclose(det[1, :5], [135, 135, 165, 165, 0.7])
    assert postprocess(pred, 0.95, 0.4, 100).shape == (0, 6)
    assert len(postprocess(pred, 0.1, 0.4, 1)) == 1


def test_ap_hand_made_pr_case():
    # 3 ground truths; ranked detections TP FP TP FP TP
    tp = np.array([1, 0, 1, 0, 1], bool)
    rec, prec, _ = pr_curve([0.9, 0.8, 0.7, 0.6, 0.5], tp, 3)
    assert np.allclose(rec, [1 / 3, 1 / 3, 2 / 3, 2 / 3, 1])
    assert np.allclose(prec, [1, 0.5, 2 / 3, 0.5, 0.6])
    # all-point interpolation: 1/3 * 1 + 1/3 * 2/3 + 1/3 * 0.6
    assert average_precision(rec, prec) == pytest.approx((1 + 2 / 3 + 0.6) / 3)
    assert average_precision([0.5], [1.0]) == pytest.approx(0.5)
    assert average_precision([], []) == 0.0


def test_matching_and_precision_recall():
    gt = np.array([[0, 0, 10, 10], [20, 0, 30, 10]])
    det = np.array([[0, 0, 10, 10, 0.9, 0],        # TP
                    [0, 0, 10, 9, 0.8, 0],         # duplicate of the first GT -> FP
                    [21, 0, 31, 10, 0.3, 0],       # IoU 9/11 with GT 2: TP at 0.5, FP at 0.95
                    [50, 50, 60, 60, 0.7, 0]])     # FP
    assert match_image(det, gt, 0.5).tolist() == [True, False, True, False]
    assert match_image(det, gt, 0.95).tolist() == [True, False, False, False]
    r = evaluate_detections([det], [gt], conf_threshold=0.5, iou_thresholds=(0.5,))["iou_0.50"]
    # at score >= 0.5: 3 detections, 1 TP -> P 1/3, R 1/2; AP over all four ranked
    assert (r["tp"], r["fp"], r["fn"]) == (1, 2, 1)
    assert r["precision"] == pytest.approx(1 / 3) and r["recall"] == pytest.approx(0.5)
    # ranked: TP(.9) FP(.8) FP(.7) TP(.3): AP = 0.5 * 1 + 0.5 * 0.5
    assert r["ap"] == pytest.approx(0.75)
    none = evaluate_detections([np.zeros((0, 6))], [gt], 0.5, (0.5,))["iou_0.50"]
    assert none["precision"] is None and none["recall"] == 0.0 and none["ap"] == 0.0
