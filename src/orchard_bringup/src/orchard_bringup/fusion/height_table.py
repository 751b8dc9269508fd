"""The paper's table 2 (sec. 8.1): height per method against the truth.

Over the true trees seen in at least ``min_seen`` frames (the paper: "frames where each tree
appears more than once"; seen = full in that frame's FrameTruth, or, without frame truth, the
method's own views) and estimated at least once by the method: per tree the mean estimate minus
the true height; ``mean_error_cm`` is the mean absolute error and ``std_cm`` the standard
deviation of the absolute errors (ddof 1), as orchard_pcp/evaluate.py scores the pipeline, plus
the signed mean (``bias_cm``) and the RMSE. ``trees_detected`` counts the true trees the method
estimated at least once (scored or not), ``trees_scored`` those in the error figures.
"""
import math

import numpy as np


def height_table(trees, methods, seen=None, min_seen=2, quantity="height"):
    """{method: figures} of per-tree entries ``{"truth": {"id", quantity, ...} | None,
    quantity: {method: {"mean", "n", ...}}}``; seen: {true id: frames} or None."""
    out = {}
    for m in methods:
        errors, per_tree, detected = [], [], 0
        for t in trees:
            truth = t.get("truth")
            est = (t.get(quantity) or {}).get(m) or {}
            if truth is None or est.get("mean") is None:
                continue
            tv = truth.get(quantity)
            if tv is None or not math.isfinite(tv):
                continue
            detected += 1
            views = seen.get(truth["id"], 0) if seen is not None else est.get("n", 0)
            if views < min_seen:
                continue
            err = est["mean"] - tv
            errors.append(err)
            per_tree.append(dict(id=truth["id"], truth=tv, estimate=est["mean"], n=est.get("n", 0),
                                 error_cm=100.0 * err))
        e = np.abs(np.array(errors))
        out[m] = dict(
            mean_error_cm=float(100 * e.mean()) if len(e) else None,
            std_cm=float(100 * np.std(e, ddof=1)) if len(e) > 1 else None,
            bias_cm=float(100 * np.mean(errors)) if len(e) else None,
            rmse_cm=float(100 * math.sqrt(np.mean(np.square(errors)))) if len(e) else None,
            trees_detected=detected, trees_scored=int(len(e)), per_tree=per_tree)
    return out
