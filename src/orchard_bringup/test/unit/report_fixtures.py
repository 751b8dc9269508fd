"""Small report inputs written the way the contracts (notes/contracts.md) describe them: a 2 x 2
orchard, four true trees, three of them estimated (true tree 3 is missed), PCP, YOLOv3-tiny and the
fused detector ran, YOLOv3 did not."""
import json
import os

TRUTH = [
    {"id": 0, "row": 0, "x": 0.0, "y": 0.0, "height": 2.00, "trunk_diameter": 0.10, "crown_width": 1.2},
    {"id": 1, "row": 0, "x": 1.5, "y": 0.0, "height": 2.50, "trunk_diameter": 0.12, "crown_width": 1.4},
    {"id": 2, "row": 1, "x": 0.0, "y": 4.0, "height": 3.00, "trunk_diameter": 0.11, "crown_width": 1.3},
    {"id": 3, "row": 1, "x": 1.5, "y": 4.0, "height": 1.80, "trunk_diameter": 0.09, "crown_width": 1.1},
]

# Per estimated tree: (estimate id, true index, dx, dy, pcp height, tiny height, fused height)
ESTIMATES = [(10, 0, 0.02, -0.01, 2.10, 1.90, 2.05),
             (11, 1, -0.03, 0.00, 2.40, 2.70, 2.45),
             (12, 2, 0.00, 0.04, 3.05, None, 3.02)]

# Signed height errors (cm) the estimates above give, per method.
ERRORS_CM = {"pcp": [10.0, -10.0, 5.0], "yolov3-tiny": [-10.0, 20.0], "fused": [5.0, -5.0, 2.0]}

PNG_1X1 = bytes.fromhex(
    "89504e470d0a1a0a0000000d4948445200000001000000010802000000907753de"
    "0000000c4944415408d763f8cfc000000301010018dd8db00000000049454e44ae426082")


def world():
    return {"rows": 2, "trees_per_row": 2, "row_spacing": 4.0, "tree_spacing": 1.5, "row_angle": 0.0,
            "missing": 0, "height_min": 1.5, "height_max": 3.0, "seed": 7, "season": "leafy", "day": 0,
            "trees": 4}


def mission():
    return {
        "world": world(),
        "mission": {"finished": True, "stopped_in": None, "reason": None, "collisions": 0, "skipped_waypoints": 1,
                    "failed_goals": 0, "flight_time_s": 321.5, "wall_time_s": 654.3, "sim_time_s": 330.0,
                    "real_time_factor": 0.5,
                    "path_length_m": {"scouting": 123.4, "collection": 56.7, "lane_pass": 0.0},
                    "planning": {"segments": 4, "planned": 4, "retries": 1, "median_ms": 120.0, "p95_ms": 300.0,
                                 "total_s": 0.9}},
        "waypoints": [{"index": i, "tree_id": t["id"], "pose": [t["x"], t["y"] - 1.5, 2.0, 1.57],
                       "status": "skipped" if i == 3 else "visited", "planner": "rrt", "plan_time_s": 0.1,
                       "path_length_m": 3.0, "message": "", "hover": [10.0 * i, 10.0 * i + 5]}
                      for i, t in enumerate(TRUTH)],
        "paths": {"scouting": [[-2.0, -2.0, 3.5], [4.0, -2.0, 3.5], [4.0, 6.0, 3.5], [-2.0, 6.0, 3.5]],
                  "collection": [[0.0, -1.5, 2.0], [1.5, -1.5, 2.0], [0.0, 2.5, 2.0]],
                  "planned": [[[0.0, -1.5, 2.0], [1.5, -1.5, 2.0]], [[1.5, -1.5, 2.0], [0.0, 2.5, 2.0]]]},
        "truth": TRUTH,
        "files": {"bag": "mission.bag", "map": "map.bt", "trees_csv": "trees.csv",
                  "localisation": "localisation.json", "top_view": "top_view.png"},
    }


def localisation():
    return {"found": 4, "missed": 0, "spurious": 0, "max_deviation_m": 0.042, "mean_deviation_m": 0.021,
            "max_abs_dx_m": 0.03, "max_abs_dy_m": 0.04, "rows_estimated": 2, "rows_true": 2, "rows_correct": True,
            "trees_in_wrong_row": 0, "meets_paper": True, "centre_method": "auto",
            "world": {k: v for k, v in world().items() if k != "trees"},
            "mission": {"scouting_waypoints": 40, "flight_time_s": 200.0},
            "truth": {"trees": 4}}


def _estimate(mean, std=0.05, n=3):
    return {"mean": mean, "std": std, "n": n}


def perception():
    trees = []
    for est_id, ti, dx, dy, pcp, tiny, fused in ESTIMATES:
        t = TRUTH[ti]
        height = {"pcp": _estimate(pcp), "fused": _estimate(fused)}
        if tiny is not None:
            height["yolov3-tiny"] = _estimate(tiny, n=2)
        trees.append({"id": est_id, "row": t["row"], "x": t["x"] + dx, "y": t["y"] + dy,
                      "truth": {k: t[k] for k in ("id", "x", "y", "height", "trunk_diameter", "crown_width")},
                      "height": height,
                      "trunk_diameter": {"pcp": dict(_estimate(t["trunk_diameter"] + 0.01, 0.005), stem_views=1)},
                      "crown_width": {"pcp": _estimate(t["crown_width"] - 0.1, 0.1)}})
    iou = {"iou_0.25": {"tp": 90, "fp": 10, "fn": 10, "precision": 0.9, "recall": 0.9, "ap": 0.88},
           "iou_0.50": {"tp": 80, "fp": 20, "fn": 20, "precision": 0.8, "recall": 0.8, "ap": 0.75},
           "iou_0.75": {"tp": 40, "fp": 60, "fn": 60, "precision": 0.4, "recall": 0.4, "ap": 0.3}}
    return {
        "source": "live", "machine": "Test CPU @ 1.0GHz",
        "methods": {
            "pcp": {"ran": True, "frames": 20, "detections": 55, "fps": 1.7,
                    "processing_ms": {"mean": 590.0, "median": 580.0},
                    "evaluation": {"tp": 50, "fp": 5, "fn": 2, "precision": 50 / 55.0, "recall": 50 / 52.0}},
            "yolov3-tiny": {"ran": True, "frames": 20, "detections": 60, "fps": 12.5,
                            "processing_ms": {"mean": 80.0, "median": 79.0}, "layers": 24, "parameters": 8669876,
                            "evaluation": iou},
            "yolov3": {"ran": False, "reason": "no trained YOLOv3 weights"},
            "fused": {"ran": True, "frames": 20, "detections": 51, "fps": 1.6,
                      "processing_ms": {"mean": 640.0, "median": 630.0},
                      "evaluation": {"tp": 50, "fp": 1, "fn": 2, "precision": 50 / 51.0, "recall": 50 / 52.0}},
        },
        "trees": trees,
        "examples": [{"file": "frames/example_0.png", "stamp": 12.5, "methods": ["pcp", "yolov3-tiny"]}],
    }


def write_json(path, data):
    with open(path, "w") as f:
        json.dump(data, f, indent=1)


def write_inputs(folder, mission_json=True, localisation_json=True, perception_json=True, frames=True):
    """Write the chosen inputs (and the example frame) into folder; returns folder as a str."""
    folder = str(folder)
    os.makedirs(folder, exist_ok=True)
    if mission_json:
        write_json(os.path.join(folder, "mission.json"), mission())
    if localisation_json:
        write_json(os.path.join(folder, "localisation.json"), localisation())
    if perception_json:
        write_json(os.path.join(folder, "perception.json"), perception())
    if frames:
        os.makedirs(os.path.join(folder, "frames"), exist_ok=True)
        with open(os.path.join(folder, "frames", "example_0.png"), "wb") as f:
            f.write(PNG_1X1)
    return folder
