"""Test-set evaluation in the paper's table 1 layout (section 8; ROS-free).

``evaluate_runner(runner, dataset, split)`` runs ``detect`` on every image of a split (batch 1,
the timing of a live stream), matches the detections to the labelled boxes at IoU 0.25 / 0.50 /
0.75 (metrics.py) and measures frames per second over the whole per-image pipeline (resize,
network, decoding, NMS). Precision and recall are counted at the detector's confidence threshold
(DetectorConfig.conf_threshold); AP ranks every detection down to ``AP_CONF_THRESHOLD``.
``format_table`` prints the paper's table 1 (method, precision, recall, layers, parameters, FPS,
plus AP); ``report_entry`` is the ``detection.<method>`` block of the mission's report.json.
"""
import os
import time

import numpy as np
from orchard_plumbing.cpu import cpu_name

from .data import YoloDataset, load_image_rgb
from .detect import DetectorConfig, detect
from .metrics import IOU_THRESHOLDS, best_f1_threshold, evaluate_detections
from .score_profile import score_profile

AP_CONF_THRESHOLD = 0.01    # lowest score ranked for AP (PyTorch-YOLOv3's evaluation uses 0.01)
PAPER_TABLE1 = {            # the paper's table 1: precision, recall (%), layers, parameters, FPS (RTX 3070)
    "yolov3": {"iou_0.25": (78.04, 81.42), "iou_0.50": (63.53, 70.09), "iou_0.75": (22.53, 29.58),
               "layers": 53, "parameters": 6.1e7, "fps": 65.5},
    "yolov3-tiny": {"iou_0.25": (76.55, 80.39), "iou_0.50": (52.86, 63.99), "iou_0.75": (3.31, 14.15),
                    "layers": 23, "parameters": 8.6e6, "fps": 104.2},
}


def ground_truth_boxes(labels, width, height):
    """(n, 4) xyxy pixels of normalised ``class cx cy w h`` labels."""
    g = np.zeros((len(labels), 4))
    if len(labels):
        g[:, 0] = (labels[:, 1] - labels[:, 3] / 2) * width
        g[:, 1] = (labels[:, 2] - labels[:, 4] / 2) * height
        g[:, 2] = (labels[:, 1] + labels[:, 3] / 2) * width
        g[:, 3] = (labels[:, 2] + labels[:, 4] / 2) * height
    return g


def evaluate_runner(runner, data, split="test", config=None, limit=None, warmup=2, progress=False,
                    timing_images=0):
    """Metrics dict of a runner (detect.TorchRunner / export.OnnxRunner) on a dataset split.

    FPS: a second pass over the images (the first ``timing_images``, 0 = all) at the operating
    threshold, batch 1, resize + network + decoding + NMS per image."""
    config = (config or DetectorConfig()).validate()
    ds = YoloDataset(data, split, img_size=None, limit=limit)
    # Rank every detection down to AP_CONF_THRESHOLD; P / R use config.conf_threshold.
    low = DetectorConfig(**dict(config.to_dict(), conf_threshold=min(AP_CONF_THRESHOLD, config.conf_threshold)))
    images = [load_image_rgb(p) for p in ds.images]
    for im in images[:warmup]:
        detect(runner, im, low)
    dets, gts, times = [], [], []
    it = range(len(images))
    if progress:
        try:
            from tqdm import tqdm
            it = tqdm(it, desc="evaluate %s" % split, unit="img")
        except ImportError:
            pass
    for i in it:
        im = images[i]
        dets.append(detect(runner, im, low))
        gts.append(ground_truth_boxes(ds.labels[i], im.shape[1], im.shape[0]))
    # Speed at the operating point (the detector as deployed), a second pass over the same images.
    for im in images[:timing_images or len(images)]:
        t0 = time.perf_counter()
        detect(runner, im, config)
        times.append(time.perf_counter() - t0)
    res = evaluate_detections(dets, gts, config.conf_threshold, IOU_THRESHOLDS)
    res["score_profile"] = score_profile([d[:, 4] for d in dets], config.conf_threshold)
    thr, f1 = best_f1_threshold(dets, gts, 0.5)
    mean_t = float(np.mean(times)) if times else float("nan")
    res.update(images=len(images), ms_per_image=1000.0 * mean_t, fps=1.0 / mean_t if times else None,
               conf_threshold=config.conf_threshold, nms_threshold=config.nms_threshold,
               ap_conf_threshold=AP_CONF_THRESHOLD, img_size=config.img_size, resize_mode=config.resize_mode,
               best_f1_conf_threshold_iou50=thr, best_f1_iou50=f1, machine=cpu_name(),
               threads=getattr(runner, "threads", None), split=split, list=os.path.abspath(ds.list_path))
    return res


def report_entry(res, summary, runtime):
    """The ``detection.<method>`` block of report.json (DESIGN.md) from evaluate_runner's result."""
    out = {k: dict(precision=res[k]["precision"], recall=res[k]["recall"], ap=res[k]["ap"])
           for k in ("iou_0.25", "iou_0.50", "iou_0.75")}
    out.update(fps=res["fps"], layers=summary["layers"], parameters=summary["parameters"],
               conv_layers=summary.get("conv_layers"), runtime=runtime, machine=res.get("machine"),
               images=res["images"])
    return out


def _pct(v):
    return "-" if v is None else "%.2f%%" % (100.0 * v)


def format_table(rows, with_paper=True):
    """The paper's table 1 layout; rows: [(method name, result, summary)]."""
    head = "%-24s %10s %10s %10s %7s %11s %8s" % ("Method", "Precision", "Recall", "AP", "Layers", "Parameters",
                                                  "FPS")
    lines = [head, "-" * len(head)]
    for name, res, summary in rows:
        for k, label in (("iou_0.25", "IoU 25"), ("iou_0.50", "IoU 50"), ("iou_0.75", "IoU 75")):
            r = res[k]
            lines.append("%-24s %10s %10s %10s %7d %11.2e %8.1f" % (
                "%s %s" % (name, label), _pct(r["precision"]), _pct(r["recall"]), _pct(r["ap"]),
                summary["layers"], summary["parameters"], res["fps"] or 0.0))
    if with_paper:
        lines.append("")
        lines.append("paper (table 1, RTX 3070, real orchard; 'Avg. Precision' column):")
        for name, p in PAPER_TABLE1.items():
            for k, label in (("iou_0.25", "IoU 25"), ("iou_0.50", "IoU 50"), ("iou_0.75", "IoU 75")):
                lines.append("%-24s %9.2f%% %9.2f%% %10s %7d %11.2e %8.1f" % (
                    "%s %s" % (name, label), p[k][0], p[k][1], "", p["layers"], p["parameters"], p["fps"]))
    return "\n".join(lines)
