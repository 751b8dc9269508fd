import pytest

from orchard_bringup.fusion.height_table import height_table


def tree(tid, truth_h, est):
    return dict(truth=None if truth_h is None else dict(id=tid, height=truth_h),
                height={m: dict(mean=v, n=3) for m, v in est.items()})


def test_table_of_absolute_errors_over_trees_seen_twice():
    trees = [tree(0, 2.0, dict(pcp=2.1, fused=2.05)), tree(1, 1.5, dict(pcp=1.3)), tree(2, 1.8, dict(pcp=1.9)),
             tree(3, None, dict(pcp=1.0))]                 # no truth (spurious): not scored
    t = height_table(trees, ["pcp", "fused", "yolov3"], seen={0: 5, 1: 2, 2: 1}, min_seen=2)
    assert t["pcp"]["trees_detected"] == 3 and t["pcp"]["trees_scored"] == 2
    assert t["pcp"]["mean_error_cm"] == pytest.approx(15.0)
    assert t["pcp"]["std_cm"] == pytest.approx(7.0710678, rel=1e-6)
    assert t["pcp"]["bias_cm"] == pytest.approx(-5.0)
    assert t["fused"]["mean_error_cm"] == pytest.approx(5.0) and t["fused"]["std_cm"] is None
    assert t["yolov3"]["trees_detected"] == 0 and t["yolov3"]["mean_error_cm"] is None


def test_without_frame_truth_the_views_count_as_seen():
    t = height_table([tree(0, 2.0, dict(pcp=2.1))], ["pcp"], seen=None, min_seen=2)
    assert t["pcp"]["trees_scored"] == 1
    t = height_table([tree(0, 2.0, dict(pcp=2.1))], ["pcp"], seen=None, min_seen=4)
    assert t["pcp"]["trees_scored"] == 0
