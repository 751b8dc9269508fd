"""Per-tree estimates from every view of both methods (beyond the paper).

Per tree and quantity (height, trunk diameter, crown width), per method: the views' mean, sample
standard deviation (ddof 1; None for a single view) and count, after a robust cut: with three views
or more, a view farther than ``mad_k`` x max(1.4826 x MAD, floor) from the method's median is
dropped (a crown clump taken for a tree, a box cut by a branch). ``mad_k`` 0 keeps every view. The
floor (heights: the method's sigma floor below) keeps the cut from firing on views that agree with
each other better than the method can measure: a tree seen as two groups of views (two lanes) would
otherwise lose the smaller group whole, and one view more or less would move its mean by the gap.

Fused value: the inverse-variance mean of all kept views of all methods, each view weighted by
1 / max(s_m, floor_m)^2 with s_m its method's sample std on that tree (floor_m alone for a single
view): a method that scatters on a tree counts less there, and the floor keeps a method that
happens to agree with itself over two views from taking all the weight. ``std`` of the fused value
is the weighted spread of the views around it and ``sigma_mean`` = 1 / sqrt(sum of weights) its
standard error; ``n`` is the number of views.
"""
import math

import numpy as np

QUANTITIES = ("height", "trunk_diameter", "crown_width")
FUSED = "fused"
MAD_SCALE = 1.4826   # MAD -> standard deviation for normal noise


def robust_values(values, mad_k, floor=0.0):
    """(kept values, number dropped) of the finite values after the MAD cut (scale at least floor)."""
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=np.float64)
    if mad_k <= 0 or len(v) < 3:
        return v, 0
    med = np.median(v)
    scale = max(MAD_SCALE * np.median(np.abs(v - med)), floor)
    if scale <= 0:
        return v, 0
    keep = np.abs(v - med) <= mad_k * scale
    return v[keep], int((~keep).sum())


def method_stats(values, mad_k=0.0, floor=0.0):
    """{"mean", "std", "n", "dropped"} of one method's views (mean None without a finite view)."""
    v, dropped = robust_values(values, mad_k, floor)
    if not len(v):
        return dict(mean=None, std=None, n=0, dropped=dropped)
    return dict(mean=float(v.mean()), std=float(v.std(ddof=1)) if len(v) > 1 else None,
                n=int(len(v)), dropped=dropped)


def fuse(values_by_method, floors, mad_k=0.0, cut_floors=None):
    """Fused {"mean", "std", "sigma_mean", "n"} of {method: [values]}; floors: {method: m}
    (a method missing from floors uses the largest floor given); cut_floors: {method: m}, the
    MAD cut's scale floors (none by default)."""
    default_floor = max(floors.values()) if floors else 0.1
    xs, ws = [], []
    for method, values in values_by_method.items():
        v, _ = robust_values(values, mad_k, (cut_floors or {}).get(method, 0.0))
        if not len(v):
            continue
        floor = floors.get(method, default_floor)
        s = float(v.std(ddof=1)) if len(v) > 1 else 0.0
        w = 1.0 / max(s, floor) ** 2
        xs.extend(v.tolist())
        ws.extend([w] * len(v))
    if not xs:
        return dict(mean=None, std=None, sigma_mean=None, n=0)
    x, w = np.array(xs), np.array(ws)
    mean = float(np.sum(w * x) / np.sum(w))
    std = float(math.sqrt(np.sum(w * (x - mean) ** 2) / np.sum(w))) if len(x) > 1 else None
    return dict(mean=mean, std=std, sigma_mean=float(1.0 / math.sqrt(np.sum(w))), n=int(len(x)))


def cut_floors(quantity, floors):
    """The MAD cut's scale floors of a quantity: the methods' sigma floors for heights (they are
    height errors), none for the widths."""
    return dict(floors) if quantity == "height" else {}


def tree_estimates(views, floors, mad_k=0.0):
    """{quantity: {method: stats, ..., "fused": stats}} of one tree's views.

    views: iterable of (method, {quantity: value}) pairs. A method with no finite value of a
    quantity is absent from that quantity; "fused" is present when any method is."""
    by_q = {q: {} for q in QUANTITIES}
    for method, values in views:
        for q in QUANTITIES:
            v = values.get(q)
            if v is not None and math.isfinite(v):
                by_q[q].setdefault(method, []).append(float(v))
    out = {}
    for q, per_method in by_q.items():
        if not per_method:
            out[q] = {}
            continue
        cut = cut_floors(q, floors)
        entry = {m: method_stats(v, mad_k, cut.get(m, 0.0)) for m, v in sorted(per_method.items())}
        entry[FUSED] = fuse(per_method, floors, mad_k, cut)
        out[q] = entry
    return out
