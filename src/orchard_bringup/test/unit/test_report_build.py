"""report.json's content from small contract-shaped inputs: DESIGN.md's keys, the figures computed
from the inputs, the paper's figures beside them, and methods or inputs that are missing."""
import json
import math
import os

import pytest

import report_fixtures as fx
from orchard_bringup.report import ReportInputError, write_report
from orchard_bringup.report.build import height_stats


@pytest.fixture
def full(tmp_path):
    return write_report(fx.write_inputs(tmp_path))


def test_design_keys_present(full):
    for key in ("world", "mission", "localisation", "detection", "height", "trees", "paper", "machine"):
        assert key in full
    for key in ("rows", "trees_per_row", "row_spacing", "tree_spacing", "seed", "season", "trees"):
        assert key in full["world"]
    for key in ("finished", "collisions", "skipped_waypoints", "flight_time_s", "wall_time_s"):
        assert key in full["mission"]
    assert set(full["mission"]["path_length_m"]) >= {"scouting", "collection"}
    for key in ("found", "missed", "spurious", "max_deviation_m", "mean_deviation_m"):
        assert key in full["localisation"]
    for method in ("pcp", "fused"):
        assert {"precision", "recall", "fps"} <= set(full["detection"][method])
    for iou in ("iou_0.25", "iou_0.50", "iou_0.75"):
        assert {"precision", "recall", "ap"} <= set(full["detection"]["yolov3-tiny"][iou])
    assert {"fps", "layers", "parameters"} <= set(full["detection"]["yolov3-tiny"])
    for method in ("pcp", "yolov3-tiny", "fused"):
        assert {"mean_error_cm", "std_cm", "trees_detected"} <= set(full["height"][method])


def test_values_copied_from_inputs(full):
    assert full["world"]["trees"] == 4 and full["world"]["seed"] == 7
    assert full["mission"]["path_length_m"] == {"scouting": 123.4, "collection": 56.7, "lane_pass": 0.0}
    assert full["mission"]["waypoints"] == {"total": 4, "visited": 3, "skipped": 1, "failed": 0}
    assert full["localisation"]["max_deviation_m"] == 0.042
    assert full["localisation"]["within_paper_max_deviation"] is True
    assert full["localisation"]["scouting_flight"]["scouting_waypoints"] == 40
    assert full["detection"]["pcp"]["precision"] == pytest.approx(50 / 55.0)
    assert full["detection"]["yolov3-tiny"]["iou_0.50"]["ap"] == 0.75
    assert full["detection"]["yolov3-tiny"]["parameters"] == 8669876
    assert full["machine"]["cpu"] == "Test CPU @ 1.0GHz"
    assert full["source"] == "live"


def test_height_figures_from_trees(full):
    for method, errors in fx.ERRORS_CM.items():
        h = full["height"][method]
        abs_errors = [abs(e) for e in errors]
        mean = sum(abs_errors) / len(abs_errors)
        assert h["source"] == "trees"
        assert h["mean_error_cm"] == pytest.approx(mean)
        assert h["std_cm"] == pytest.approx(math.sqrt(sum((a - mean) ** 2 for a in abs_errors) / (len(errors) - 1)))
        assert h["bias_cm"] == pytest.approx(sum(errors) / len(errors))
        assert h["max_error_cm"] == pytest.approx(max(abs_errors))
        assert h["trees_detected"] == h["trees_scored"] == len(errors)
        assert h["trees_total"] == 4  # true tree 3 was never estimated: it still counts


def test_tree_seen_once_detected_but_not_scored(tmp_path):
    folder = fx.write_inputs(tmp_path)
    p = fx.perception()
    p["trees"][0]["height"]["pcp"]["n"] = 1
    fx.write_json(os.path.join(folder, "perception.json"), p)
    h = write_report(folder)["height"]["pcp"]
    assert h["trees_detected"] == 3 and h["trees_scored"] == 2
    assert h["mean_error_cm"] == pytest.approx(7.5)  # |-10| and |5| only


def test_a_perception_method_that_stopped_is_in_the_mission_table(tmp_path):
    folder = fx.write_inputs(tmp_path)
    m = fx.mission()
    m["mission"]["perception"] = {
        "yolo": {"ran": True, "frames_sent": 30, "frames_answered": 6, "stopped": True, "stopped_at_s": 41.5,
                 "stopped_reason": "its node is gone (nothing publishes /yolo/detections)"},
        "pcp": {"ran": True, "frames_sent": 30, "frames_answered": 30, "stopped": False},
        "none": {"ran": False, "frames_sent": 30, "frames_answered": 0, "stopped": False}}
    fx.write_json(os.path.join(folder, "mission.json"), m)
    write_report(folder)
    text = open(os.path.join(folder, "report.md")).read()
    assert "| YOLO (frames sent while recording) | 6 of 30 frames answered; **stopped** after 41.5 s (sim): " \
           "its node is gone (nothing publishes /yolo/detections) |" in text
    assert "| PCP (frames sent while recording) | 30 of 30 frames answered |" in text
    assert "NONE" not in text                                   # a method that never ran is not listed


def test_height_figures_of_perception_json_preferred(tmp_path):
    folder = fx.write_inputs(tmp_path)
    p = fx.perception()
    p["height"] = {"pcp": {"mean_error_cm": 6.5, "std_cm": 1.25, "bias_cm": -0.5, "rmse_cm": 7.0,
                           "trees_detected": 3, "trees_scored": 3,
                           "per_tree": [{"id": 0, "error_cm": -9.0}, {"id": 1, "error_cm": 4.0}]}}
    fx.write_json(os.path.join(folder, "perception.json"), p)
    h = write_report(folder)["height"]
    assert h["pcp"]["source"] == "perception.json"
    assert (h["pcp"]["mean_error_cm"], h["pcp"]["std_cm"], h["pcp"]["bias_cm"]) == (6.5, 1.25, -0.5)
    assert h["pcp"]["max_error_cm"] == 9.0 and "per_tree" not in h["pcp"]
    assert h["fused"]["source"] == "trees"  # not in perception.json's "height": computed here


def test_height_stats_on_known_errors():
    s = height_stats([10.0, -20.0])
    assert s["mean_error_cm"] == pytest.approx(15.0)
    assert s["std_cm"] == pytest.approx(math.sqrt(50.0))
    assert s["bias_cm"] == pytest.approx(-5.0)
    assert s["max_error_cm"] == pytest.approx(20.0)
    assert height_stats([3.0])["std_cm"] is None
    assert height_stats([])["mean_error_cm"] is None


def test_paper_figures_beside_ours(full):
    assert full["detection"]["yolov3-tiny"]["iou_0.50"]["paper"] == {"precision": 0.5286, "recall": 0.6399}
    assert full["detection"]["yolov3-tiny"]["paper"] == {"layers": 23, "parameters": 8.6e6, "fps": 104.2}
    assert full["detection"]["pcp"]["paper"] == {"precision": 0.7672, "recall": 0.862, "fps": 2.1}
    assert full["height"]["pcp"]["paper"]["mean_error_cm"] == 20.4
    assert full["height"]["yolov3-tiny"]["paper"]["std_cm"] == 17.74
    assert "paper" not in full["height"]["fused"]  # the paper had no fused detector
    table1 = full["paper"]["table1"]
    assert table1["yolov3"]["iou_0.25"] == {"precision": 0.7804, "recall": 0.8142}
    assert table1["yolov3"]["layers"] == 53 and table1["yolov3"]["parameters"] == 6.1e7
    assert full["paper"]["table2"]["yolov3"] == {"mean_error_cm": 20.6, "std_cm": 15.16, "trees_detected": 25,
                                                 "trees_total": 25}
    assert full["paper"]["mapping"]["max_deviation_m"] == 0.05


def test_method_that_did_not_run_has_reason_not_zeros(full):
    assert full["detection"]["yolov3"] == {"ran": False, "reason": "no trained YOLOv3 weights"}
    assert full["height"]["yolov3"] == {"ran": False, "reason": "no trained YOLOv3 weights"}


def test_method_absent_from_perception_is_not_run(tmp_path):
    folder = fx.write_inputs(tmp_path)
    p = fx.perception()
    del p["methods"]["fused"]
    fx.write_json(os.path.join(folder, "perception.json"), p)
    report = write_report(folder)
    assert report["detection"]["fused"]["ran"] is False
    assert "perception.json" in report["detection"]["fused"]["reason"]


def test_per_tree_estimates_and_missed_tree(full):
    trees = full["trees"]
    assert [t["id"] for t in trees if t["estimated"]] == [10, 11, 12]
    missed = [t for t in trees if not t["estimated"]]
    assert len(missed) == 1 and missed[0]["truth"]["id"] == 3
    t10 = trees[0]
    assert t10["height"]["pcp"]["error_cm"] == pytest.approx(10.0)
    assert t10["position_error_m"] == pytest.approx(math.hypot(0.02, 0.01))
    assert t10["trunk_diameter"]["pcp"]["error_cm"] == pytest.approx(1.0)


def test_bag_playback_without_mission_or_truth(tmp_path):
    """A real bag: perception only, no truth, no evaluation: figures are null, never zeros."""
    p = fx.perception()
    p["source"] = "bag"
    for m in p["methods"].values():
        m.pop("evaluation", None)
    for t in p["trees"]:
        t["truth"] = None
    os.makedirs(tmp_path / "frames")
    fx.write_json(str(tmp_path / "perception.json"), p)
    report = write_report(str(tmp_path))
    assert report["inputs"] == {"mission.json": False, "localisation.json": False, "perception.json": True}
    assert report["mission"]["ran"] is False and "mission.json" in report["mission"]["reason"]
    assert report["world"]["ran"] is False
    assert report["localisation"]["ran"] is False
    pcp = report["detection"]["pcp"]
    assert pcp["ran"] is True and pcp["fps"] == 1.7
    assert pcp["precision"] is None and pcp["recall"] is None and pcp["evaluated"] is False
    assert report["detection"]["yolov3-tiny"]["iou_0.50"]["precision"] is None
    h = report["height"]["pcp"]
    assert h["mean_error_cm"] is None and h["trees_detected"] is None and h["evaluated"] is False
    assert h["trees_estimated"] == 3
    assert report["examples"][0]["exists"] is False  # the frame file was not written


def test_a_bag_without_tf_says_its_positions_are_camera_relative(tmp_path):
    from orchard_bringup.report.tables import trees_table
    p = fx.perception()
    p["source"] = "bag"
    tree = next(t for t in p["trees"] if t.get("height"))
    tree["height"].pop("pcp", None)          # PCP measured nothing there: the fused height is YOLO's
    fx.write_json(str(tmp_path / "perception.json"), p)
    fixed = {"pitch_deg": 4.0, "roll_deg": -1.0, "height_m": 1.2, "source": "gravity from /camera/accel/sample"}
    fx.write_json(str(tmp_path / "playback.json"), {"source": "bag", "fixed_camera": fixed})
    report = write_report(str(tmp_path))
    assert report["camera_pose"] == {"source": "fixed camera", "fixed_camera": fixed}
    notes = " ".join(trees_table(report).notes)
    assert "positions are relative to a fixed camera 1.20 m above the ground (gravity from /camera/accel/sample)" in notes
    if (tree["height"].get("fused") or {}).get("mean") is not None:
        assert "Fused heights of trees %s are YOLO's alone" % tree["id"] in notes
    with open(tmp_path / "report.md") as f:
        assert "relative to a fixed camera" in f.read()


@pytest.mark.parametrize("score, says", [(0.15, True), (0.8, False)])
def test_a_bag_whose_yolo_scores_are_unlike_its_validation_ones_is_flagged(tmp_path, score, says):
    from orchard_bringup.report.tables import trees_table
    p = fx.perception()
    p["source"] = "bag"
    fx.write_json(str(tmp_path / "perception.json"), p)
    weights = tmp_path / "mine.pt"
    fx.write_json(str(tmp_path / "mine.scores.json"), {
        "images": 100, "detections": 300, "detections_per_image": 3.0, "conf_threshold": 0.1,
        "score_quantiles": {"0.1": 0.5, "0.5": 0.8, "0.9": 0.95}})
    frames = [{"stamp": k, "detections": [{"confidence": score}, {"confidence": score}, {"confidence": 0.05}]}
              for k in range(12)]
    fx.write_json(str(tmp_path / "playback.json"), {"source": "bag", "config": {"yolo_weights": str(weights)},
                                                     "detections": {"yolo": frames}})
    report = write_report(str(tmp_path))
    prof = report["detector_profile"]
    assert prof["weights"] == "mine.pt" and prof["run"]["detections_per_image"] == 2.0   # 0.05 < threshold 0.1
    notes = " ".join(trees_table(report).notes)
    assert ("unlike those on its validation images" in notes) == says
    if says:
        assert "median score of 0.15, below the 10th percentile of its validation scores (0.50" in notes


def test_no_input_at_all(tmp_path):
    report = write_report(str(tmp_path))
    assert all(d == {"ran": False, "reason": d["reason"]} for d in report["detection"].values())
    assert report["trees"] == []
    assert os.path.exists(tmp_path / "report.json")


def test_trees_csv_of_scout_and_map_used_without_perception(tmp_path):
    folder = fx.write_inputs(tmp_path, perception_json=False, frames=False)
    with open(os.path.join(folder, "trees.csv"), "w") as f:
        f.write("id,row,x,y,height,crown_width,truth_id,truth_row,truth_x,truth_y,dx,dy,deviation\n"
                "0,0,0.0100,0.0000,,,0,0,0.0000,0.0000,0.0100,0.0000,0.0100\n"
                ",,,,,,1,0,1.5000,0.0000,,,\n")
    report = write_report(folder)
    estimated = [t for t in report["trees"] if t["estimated"]]
    assert len(estimated) == 1 and estimated[0]["position_source"] == "trees.csv"
    assert estimated[0]["truth"]["height"] == 2.0  # full truth record taken from mission.json
    assert estimated[0]["position_error_m"] == pytest.approx(0.01)
    assert "report_top_view.png" in report["plots"]


def test_nan_in_input_becomes_null(tmp_path):
    folder = fx.write_inputs(tmp_path)
    with open(os.path.join(folder, "localisation.json")) as f:
        text = f.read().replace('"mean_deviation_m": 0.021', '"mean_deviation_m": NaN')
    with open(os.path.join(folder, "localisation.json"), "w") as f:
        f.write(text)
    report = write_report(folder)
    assert report["localisation"]["mean_deviation_m"] is None
    with open(os.path.join(folder, "report.json")) as f:
        assert "NaN" not in f.read()


def test_malformed_input_named(tmp_path):
    folder = fx.write_inputs(tmp_path)
    with open(os.path.join(folder, "mission.json"), "w") as f:
        f.write('{"world": {"rows": 2,}')
    with pytest.raises(ReportInputError, match="mission.json: not valid JSON"):
        write_report(folder)
    fx.write_json(os.path.join(folder, "mission.json"), [1, 2])
    with pytest.raises(ReportInputError, match="mission.json: the top level must be a JSON object"):
        write_report(folder)
    fx.write_json(os.path.join(folder, "mission.json"), fx.mission())
    p = fx.perception()
    p["methods"]["pcp"] = 3
    fx.write_json(os.path.join(folder, "perception.json"), p)
    with pytest.raises(ReportInputError, match="perception.json: methods.pcp must be an object"):
        write_report(folder)


def test_missing_folder_raises(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        write_report(str(tmp_path / "nowhere"))


def test_report_json_on_disk_equals_returned_dict(full, tmp_path):
    with open(tmp_path / "report.json") as f:
        assert json.load(f) == full


def test_trunk_and_crown_against_truth(full):
    trunk = full["dendrometry"]["trunk_diameter"]
    assert list(trunk) == ["pcp"]  # only PCP measured trunks in the fixture
    assert trunk["pcp"]["mean_error_cm"] == pytest.approx(1.0)
    assert full["dendrometry"]["crown_width"]["pcp"]["bias_cm"] == pytest.approx(-10.0)


def test_yolo_height_variant_gets_its_own_row(tmp_path):
    folder = fx.write_inputs(tmp_path)
    p = fx.perception()
    p["trees"][0]["height"]["yolov3-tiny/depth"] = {"mean": 2.2, "std": 0.1, "n": 2}
    fx.write_json(os.path.join(folder, "perception.json"), p)
    h = write_report(folder)["height"]
    assert list(h) == ["yolov3", "yolov3-tiny", "yolov3-tiny/depth", "pcp", "fused"]
    assert h["yolov3-tiny/depth"]["mean_error_cm"] == pytest.approx(20.0)


def test_every_key_documented_in_report_md(full):
    doc_path = os.path.join(os.path.dirname(__file__), "..", "..", "REPORT.md")
    with open(doc_path) as f:
        doc = f.read()
    documented = set()
    for line in doc.splitlines():
        if line.startswith("| `"):
            first = line.split("|")[1]
            for name in first.replace("`", " ").replace(",", " ").split():
                documented.add(name)
    for key in full:
        assert key in documented or any(d.startswith(key + ".") or d.startswith(key + "[") for d in documented), key
    for section in ("mission", "localisation"):
        for key in full[section]:
            assert ("%s.%s" % (section, key) in documented or key in documented
                    or "%s.*" % section in documented), "%s.%s" % (section, key)
    for key in full["height"]["pcp"]:
        assert "height.METHOD.%s" % key in documented or key in documented, key
