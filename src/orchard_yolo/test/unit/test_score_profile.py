"""Score profiles of a detector's images and the out-of-distribution sentence of the report."""
import json

from orchard_yolo.score_profile import load_profile, out_of_distribution, profile_path, score_profile

REFERENCE = score_profile([[0.9, 0.8, 0.7], [0.95, 0.6], [0.85, 0.75, 0.7]] * 10, 0.1)


def test_profile_counts_scores_at_the_threshold_per_image():
    prof = score_profile([[0.5, 0.05, float("nan")], [], [0.2, 0.3]], 0.1)
    assert prof["images"] == 3 and prof["detections"] == 3
    assert abs(prof["detections_per_image"] - 1.0) < 1e-12
    assert abs(prof["score_quantiles"]["0.5"] - 0.3) < 1e-12
    assert score_profile([[], []], 0.1)["score_quantiles"] is None


def test_a_run_like_the_validation_is_not_flagged():
    assert out_of_distribution(score_profile([[0.8, 0.7], [0.9, 0.75, 0.6]] * 5, 0.1), REFERENCE, "YOLOv3-tiny") is None


def test_low_scores_or_odd_counts_are_flagged_and_named():
    low = out_of_distribution(score_profile([[0.15, 0.12, 0.2]] * 10, 0.1), REFERENCE, "YOLOv3-tiny")
    assert low.startswith("YOLOv3-tiny's detections here are unlike") and "median score of 0.15" in low
    many = out_of_distribution(score_profile([[0.8] * 20] * 10, 0.1), REFERENCE, "YOLOv3")
    assert "20.0 detections per image (validation: 2.7)" in many
    none = out_of_distribution(score_profile([[]] * 10, 0.1), REFERENCE, "YOLOv3")
    assert "0.0 detections per image" in none


def test_too_little_to_judge_says_nothing():
    assert out_of_distribution(score_profile([[0.1]] * 3, 0.1), REFERENCE, "m") is None     # 3 images
    assert out_of_distribution(score_profile([[0.15]] * 8, 0.1), REFERENCE, "m") is None    # 8 detections, count ok
    assert out_of_distribution(score_profile([[0.5]] * 10, 0.1), None, "m") is None


def test_the_profile_beside_the_weights_is_read(tmp_path):
    weights = tmp_path / "w.pt"
    assert profile_path(weights) == str(tmp_path / "w.scores.json")
    assert load_profile(weights) is None
    (tmp_path / "w.scores.json").write_text("{not json")
    assert load_profile(weights) is None
    (tmp_path / "w.scores.json").write_text(json.dumps(REFERENCE))
    assert load_profile(weights)["detections"] == REFERENCE["detections"]
