import numpy as np

from orchard_bringup.fusion.association import leader_cluster, nearest_tree


def test_nearest_tree_within_the_gate_only():
    trees = [[0, 0], [1.5, 0], [3.0, 0]]
    idx = nearest_tree([[0.1, 0.1], [1.4, -0.2], [2.2, 0.0], [np.nan, 0], [3.0, 0.59]], trees, 0.6)
    assert idx.tolist() == [0, 1, -1, -1, 2]
    assert nearest_tree([[0, 0]], np.zeros((0, 2)), 1.0).tolist() == [-1]
    assert nearest_tree(np.zeros((0, 2)), trees, 1.0).tolist() == []


def test_leader_cluster_finds_each_tree_of_a_row_and_keeps_neighbours_apart():
    rng = np.random.default_rng(3)
    truth = np.array([[0.0, 0.0], [1.5, 0.0], [3.0, 0.0], [0.0, 4.0]])
    pts = np.concatenate([truth[k] + rng.normal(0, 0.08, (12, 2)) for k in rng.permutation(4)])
    rng.shuffle(pts)
    pts = np.vstack([pts, [[np.nan, np.nan]]])
    labels, centres = leader_cluster(pts, 0.5)
    assert len(centres) == 4
    assert labels[-1] == -1
    for t in truth:
        assert np.min(np.linalg.norm(centres - t, axis=1)) < 0.06
    # every point of one tree carries the same label
    for t in truth:
        near = np.linalg.norm(pts[:-1] - t, axis=1) < 0.4
        assert len(set(labels[:-1][near].tolist())) == 1


def test_leader_cluster_of_nothing():
    labels, centres = leader_cluster(np.zeros((0, 2)), 0.5)
    assert len(labels) == 0 and centres.shape == (0, 2)
