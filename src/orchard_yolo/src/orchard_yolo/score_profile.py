"""How a detector scores the images it was validated on, and whether a run's images look like them.

A detector run on images unlike its training data (real orchards for weights trained on the
simulator's) still boxes things, with scores and counts unlike those of its validation split.
``score_profile`` sums up a set of images' detections at the operating threshold (detections per
image, score quantiles); ``evaluate --json`` stores the validation split's profile and the shipped
weights carry it beside them (``<weights>.scores.json``). ``out_of_distribution`` compares a run's
profile with it and returns the sentence the report prints, or None when the run looks alike.
Why not a learnt novelty detector: score statistics need nothing but the detections every run
already records, and they flag the failure users meet (weights trained on simulated whole trees
boxing soil and grass), while saying plainly that it is a hint, not a proof.
"""
import json
import os

import numpy as np

QUANTILES = (0.1, 0.5, 0.9)
MIN_IMAGES = 5            # fewer images: too few to judge a profile
COUNT_RATIO = 3.0         # detections per image this many times more or fewer than validation's
MIN_COMPARED = 10         # a run with fewer detections is judged on its count alone


def score_profile(scores_per_image, conf_threshold):
    """{images, detections_per_image, score_quantiles {"0.1", "0.5", "0.9"}, conf_threshold} of
    per-image score arrays (scores below conf_threshold are left out; quantiles None without any)."""
    kept = [np.asarray(s, dtype=np.float64) for s in scores_per_image]
    kept = [s[np.isfinite(s) & (s >= conf_threshold)] for s in kept]
    allscores = np.concatenate(kept) if kept else np.zeros(0)
    q = ({"%g" % k: float(np.quantile(allscores, k)) for k in QUANTILES} if len(allscores) else None)
    return {"images": len(kept), "detections": int(len(allscores)),
            "detections_per_image": float(len(allscores)) / len(kept) if kept else None,
            "score_quantiles": q, "conf_threshold": float(conf_threshold)}


def profile_path(weights):
    """The profile file shipped beside a weights file: ``NAME.scores.json`` for ``NAME.pt``."""
    return os.path.splitext(str(weights))[0] + ".scores.json"


def load_profile(weights):
    """The validation profile beside ``weights`` (None when there is none or it is unreadable)."""
    path = profile_path(weights)
    try:
        with open(path) as f:
            doc = json.load(f)
        return doc if isinstance(doc, dict) and "score_quantiles" in doc else None
    except (OSError, ValueError):
        return None


def out_of_distribution(run, reference, method):
    """A sentence saying how ``run``'s profile differs from the validation ``reference`` (both
    score_profile dicts), or None when they agree or either is too small to judge."""
    if not run or not reference or run.get("images", 0) < MIN_IMAGES or not reference.get("score_quantiles"):
        return None
    ref_q, ref_rate = reference["score_quantiles"], reference["detections_per_image"] or 0.0
    rate = run["detections_per_image"] or 0.0
    said = []
    if ref_rate > 0 and (rate * COUNT_RATIO < ref_rate or rate > COUNT_RATIO * ref_rate):
        said.append("%.1f detections per image (validation: %.1f)" % (rate, ref_rate))
    q = run.get("score_quantiles")
    if q and run.get("detections", 0) >= MIN_COMPARED and q["0.5"] < ref_q["0.1"]:
        said.append("a median score of %.2f, below the 10th percentile of its validation scores (%.2f; "
                    "median %.2f)" % (q["0.5"], ref_q["0.1"], ref_q["0.5"]))
    if not said:
        return None
    return ("%s's detections here are unlike those on its validation images: %s. The images may be unlike "
            "what it was trained on (its weights learnt the simulator's trees): check its boxes before "
            "trusting its figures, or fine-tune it on labelled frames of this orchard (orchard_yolo README)."
            % (method, "; ".join(said)))

