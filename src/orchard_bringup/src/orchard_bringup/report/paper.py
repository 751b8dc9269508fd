"""The paper's published figures (seeds/000_f4c8c64ccdc53151.txt, section 8.2), printed beside
ours. Fractions, not percent, so that they compare directly with report.json's figures."""

SOURCE = ("Tree detection and dendrometry by drone, section 8.2: Table 1 (214 test images, "
          "RTX 3070 GPU), Table 2 (110 RGB-D frames of 25 trees), mapping over 15 trees")

IOU_KEYS = ("iou_0.25", "iou_0.50", "iou_0.75")

# Table 1: "Avg. Precision" and Recall per IoU, layers, parameters, FPS.
TABLE1 = {
    "yolov3": {
        "iou_0.25": {"precision": 0.7804, "recall": 0.8142},
        "iou_0.50": {"precision": 0.6353, "recall": 0.7009},
        "iou_0.75": {"precision": 0.2253, "recall": 0.2958},
        "layers": 53, "parameters": 6.1e7, "fps": 65.5,
    },
    "yolov3-tiny": {
        "iou_0.25": {"precision": 0.7655, "recall": 0.8039},
        "iou_0.50": {"precision": 0.5286, "recall": 0.6399},
        "iou_0.75": {"precision": 0.0331, "recall": 0.1415},
        "layers": 23, "parameters": 8.6e6, "fps": 104.2,
    },
    "pcp": {"precision": 0.7672, "recall": 0.862, "fps": 2.1},
}

# Table 2: height mean error and standard deviation (cm); all 25 trees detected by every method.
TABLE2 = {
    "yolov3": {"mean_error_cm": 20.6, "std_cm": 15.16, "trees_detected": 25, "trees_total": 25},
    "yolov3-tiny": {"mean_error_cm": 28.2, "std_cm": 17.74, "trees_detected": 25, "trees_total": 25},
    "pcp": {"mean_error_cm": 20.4, "std_cm": 18.02, "trees_detected": 25, "trees_total": 25},
}

# Mapping: maximum deviation of the estimated (X, Y) tree centres in both X and Y.
MAPPING = {"max_deviation_m": 0.05, "trees": 15}


def reference():
    """The paper's figures as report.json's `paper` key."""
    return {"source": SOURCE, "table1": TABLE1, "table2": TABLE2, "mapping": MAPPING}
