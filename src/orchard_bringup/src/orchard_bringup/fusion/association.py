"""Which tree a detection belongs to (beyond the paper: the paper compared methods frame by frame).

With a map (``/trees/map``, the paper's sec. 4.3 tree localisation) each detection goes to the
nearest mapped stem in map x, y within a gate; farther ones stay unassociated (-1). Without a map
the trees are built from the detections themselves: leader clustering in map x, y (each point, in
arrival order, joins the nearest cluster whose running centre is within ``radius``, else starts
one), then one reassignment pass to the final centres, so the answer does not depend on which
view of a tree came first beyond the initial seeding. The radius must stay below half the tree
spacing (1.5 m in the paper's orchard) so that neighbours are not merged.
"""
import numpy as np


def nearest_tree(points_xy, trees_xy, gate):
    """(N,) index into trees_xy of each point's nearest tree within ``gate`` (m), -1 otherwise
    (also for a non-finite point)."""
    P = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
    T = np.asarray(trees_xy, dtype=np.float64).reshape(-1, 2)
    out = np.full(len(P), -1, dtype=np.int64)
    if not len(P) or not len(T):
        return out
    ok = np.all(np.isfinite(P), axis=1)
    if not ok.any():
        return out
    d = np.linalg.norm(P[ok, None, :] - T[None, :, :], axis=2)
    j = np.argmin(d, axis=1)
    near = d[np.arange(len(j)), j] <= gate
    out[np.flatnonzero(ok)[near]] = j[near]
    return out


def leader_cluster(points_xy, radius):
    """(labels (N,), centres (K, 2)) of the points clustered in x, y; -1 for non-finite points."""
    P = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
    labels = np.full(len(P), -1, dtype=np.int64)
    sums, counts = [], []
    for i, p in enumerate(P):
        if not np.all(np.isfinite(p)):
            continue
        if counts:
            c = np.array(sums) / np.array(counts)[:, None]
            d = np.linalg.norm(c - p, axis=1)
            k = int(np.argmin(d))
            if d[k] <= radius:
                labels[i] = k
                sums[k] = sums[k] + p
                counts[k] += 1
                continue
        labels[i] = len(counts)
        sums.append(p.copy())
        counts.append(1)
    if not counts:
        return labels, np.zeros((0, 2))
    centres = np.array(sums) / np.array(counts)[:, None]
    # Reassign to the final centres, then drop clusters left empty and renumber in order.
    labels = nearest_tree(P, centres, radius)
    used = sorted(set(labels[labels >= 0].tolist()))
    remap = {old: new for new, old in enumerate(used)}
    labels = np.array([remap.get(int(l), -1) for l in labels], dtype=np.int64)
    centres = np.array([P[labels == k].mean(axis=0) for k in range(len(used))]).reshape(-1, 2)
    return labels, centres
