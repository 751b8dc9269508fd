import math

import numpy as np
import pytest

from orchard_bringup.fusion.tree_fusion import fuse, method_stats, robust_values, tree_estimates


def test_the_cut_keeps_two_groups_of_views_whole_above_the_floor():
    """Two lanes' views of one tree, 6 and 5: without a floor the tight group's MAD drops the other
    group whole (one view more and nothing is dropped: the mean jumps); with the method's floor both
    stay, and one view more or less moves the mean by centimetres."""
    views = [2.545, 2.551, 2.539, 2.544, 2.546, 2.571] + [3.088, 3.076, 3.095, 3.074, 3.072]
    assert robust_values(views, 3.0)[1] == 5
    kept, dropped = robust_values(views, 3.0, floor=0.25)
    assert dropped == 0 and len(kept) == 11
    with_one_more = method_stats(views + [3.076], 3.0, 0.25)["mean"]
    assert abs(with_one_more - method_stats(views, 3.0, 0.25)["mean"]) < 0.03
    assert robust_values([2.0, 2.02, 1.98, 2.01, 1.3], 3.0, floor=0.05)[1] == 1    # a stray view still goes


def test_method_stats_mean_std_n():
    s = method_stats([2.0, 2.2, float("nan"), 2.4])
    assert s["n"] == 3 and s["mean"] == pytest.approx(2.2) and s["std"] == pytest.approx(0.2)
    assert method_stats([1.0])["std"] is None
    assert method_stats([])["mean"] is None and method_stats([])["n"] == 0


def test_mad_cut_drops_a_crown_clump_only():
    v, dropped = robust_values([2.0, 2.02, 1.98, 2.01, 1.3], 3.0)
    assert dropped == 1 and 1.3 not in v.tolist()
    assert robust_values([2.0, 2.02, 1.3], 0.0)[1] == 0            # k = 0: off


def test_fuse_weights_the_steadier_method_more():
    pcp = [2.00, 2.02, 1.98, 2.01]          # sigma ~ 0.02, floored at 0.05
    yolo = [2.3, 1.9, 2.5, 2.1]             # sigma ~ 0.26
    f = fuse({"pcp": pcp, "yolo": yolo}, {"pcp": 0.05, "yolo": 0.10})
    assert f["n"] == 8
    assert abs(f["mean"] - np.mean(pcp)) < abs(f["mean"] - np.mean(yolo))
    wp, wy = 1 / 0.05 ** 2, 1 / np.std(yolo, ddof=1) ** 2
    expected = (wp * sum(pcp) + wy * sum(yolo)) / (4 * wp + 4 * wy)
    assert f["mean"] == pytest.approx(expected)
    assert f["sigma_mean"] == pytest.approx(1 / math.sqrt(4 * wp + 4 * wy))
    assert f["std"] > 0


def test_fuse_single_method_is_its_mean():
    f = fuse({"pcp": [1.0, 1.2]}, {"pcp": 0.05})
    assert f["mean"] == pytest.approx(1.1)
    assert fuse({}, {"pcp": 0.05})["mean"] is None


def test_tree_estimates_layout():
    e = tree_estimates([("pcp", dict(height=2.0, trunk_diameter=0.05, crown_width=0.9)),
                        ("yolov3-tiny", dict(height=2.2, trunk_diameter=float("nan"), crown_width=1.1))],
                       {"pcp": 0.05, "yolov3-tiny": 0.1})
    assert set(e["height"]) == {"pcp", "yolov3-tiny", "fused"}
    assert set(e["trunk_diameter"]) == {"pcp", "fused"}
    assert e["height"]["fused"]["n"] == 2
    assert 2.0 < e["height"]["fused"]["mean"] < 2.1      # pcp's floor is tighter
