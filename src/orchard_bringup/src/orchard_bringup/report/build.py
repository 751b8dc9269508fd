"""report.json's dict from the parsed inputs (see REPORT.md for every key). Pure: no files written.

Rules: a figure that cannot be known is null, never zero; a method that did not run is
{"ran": false, "reason": ...}; the paper's figure sits beside ours under "paper"."""
import datetime
import math
import os

import numpy as np

from . import machine, paper
from .methods import BOX_METHODS, METHODS, label, ordered
from .paper import IOU_KEYS

REPORT_VERSION = 1
NO_PERCEPTION = "no perception.json in the output folder (perception did not run or was not saved)"
QUANTITIES = ("height", "trunk_diameter", "crown_width")
NO_TRUTH = "no ground truth (a bag from a real flight has none)"


def _finite(value):
    """JSON has no NaN or infinity: such numbers (and numpy scalars) become null / plain floats."""
    if isinstance(value, dict):
        return {str(k): _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    return value


def _num(value):
    """A finite float, or None for anything else (missing, null, NaN, text)."""
    if isinstance(value, bool) or value is None:
        return None
    try:
        value = float(value)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


def not_ran(reason):
    return {"ran": False, "reason": reason}


# --- world and mission -------------------------------------------------------------------------
WORLD_KEYS = ("rows", "trees_per_row", "row_spacing", "tree_spacing", "row_angle", "missing",
              "height_min", "height_max", "seed", "season", "day")


def build_world(mission, localisation):
    source = None
    if mission and isinstance(mission.get("world"), dict):
        world, source = mission["world"], "mission.json"
    elif localisation and isinstance(localisation.get("world"), dict):
        world, source = localisation["world"], "localisation.json"
    else:
        return not_ran("no mission.json or localisation.json: the world is unknown (bag playback)")
    out = {k: world.get(k) for k in WORLD_KEYS}
    out.update({k: v for k, v in world.items() if k not in out and k != "trees"})
    trees = world.get("trees")
    if isinstance(trees, list):
        trees = len(trees)
    if trees is None and mission and isinstance(mission.get("truth"), list):
        trees = len(mission["truth"])
    if trees is None and localisation and isinstance(localisation.get("truth"), dict):
        trees = localisation["truth"].get("trees")
    out["trees"] = trees
    out["source"] = source
    return out


def build_mission(mission):
    if not mission or not isinstance(mission.get("mission"), dict):
        return not_ran("no mission.json in the output folder (playback of a bag has no mission)")
    m = dict(mission["mission"])
    out = {"ran": True}
    for key in ("finished", "stopped_in", "reason", "collisions", "skipped_waypoints", "failed_goals",
                "flight_time_s", "wall_time_s", "sim_time_s", "real_time_factor"):
        out[key] = m.pop(key, None)
    lengths = m.pop("path_length_m", None) or {}
    out["path_length_m"] = {"scouting": lengths.get("scouting"), "collection": lengths.get("collection"),
                            "lane_pass": lengths.get("lane_pass")}
    out["path_length_m"].update({k: v for k, v in lengths.items() if k not in out["path_length_m"]})
    out["planning"] = m.pop("planning", None)
    out.update(m)  # anything else the executive adds is kept
    waypoints = mission.get("waypoints") or []
    counts = {"total": len(waypoints), "visited": 0, "skipped": 0, "failed": 0}
    for w in waypoints:
        status = w.get("status") if isinstance(w, dict) else None
        if status in counts:
            counts[status] += 1
    out["waypoints"] = counts
    return out


# --- localisation ------------------------------------------------------------------------------
def build_localisation(localisation):
    if not localisation:
        return not_ran("no localisation.json in the output folder (scout_and_map did not run)")
    out = {"ran": True}
    for key in ("found", "missed", "spurious", "max_deviation_m", "mean_deviation_m"):
        out[key] = localisation.get(key)
    for key, value in localisation.items():
        if key in ("world", "mission"):
            continue  # the world is report.json's own key; the scouting flight goes below
        out.setdefault(key, value)
    if isinstance(localisation.get("mission"), dict):
        out["scouting_flight"] = localisation["mission"]
    dev = _num(out.get("max_deviation_m"))
    out["paper"] = dict(paper.MAPPING)
    out["within_paper_max_deviation"] = None if dev is None else dev <= paper.MAPPING["max_deviation_m"]
    return out


# --- detection ---------------------------------------------------------------------------------
def _counts(ev):
    """One IoU's figures: precision, recall, ap, tp, fp, fn (null when absent), and any extras."""
    out = {k: ev.get(k) for k in ("precision", "recall", "ap", "tp", "fp", "fn")}
    out.update({k: v for k, v in ev.items() if k not in out})
    return out


def build_detection(perception, has_truth_reason=NO_TRUTH):
    """Table 1: per method, precision / recall (per IoU for the box detectors), FPS, layers,
    parameters, with the paper's figures beside."""
    if not perception:
        return {m: not_ran(NO_PERCEPTION) for m in METHODS}
    methods = perception.get("methods") or {}
    out = {}
    for name in ordered(set(methods) | set(METHODS)):
        m = methods.get(name)
        if m is None:
            out[name] = not_ran("not in perception.json's methods")
            continue
        if m.get("ran") is False or m.get("ran") is None and not m:
            out[name] = not_ran(m.get("reason") or "no reason given in perception.json")
            continue
        entry = {"ran": True}
        ev = m.get("evaluation")
        if name in BOX_METHODS:
            for iou in IOU_KEYS:
                e = (ev or {}).get(iou) if isinstance(ev, dict) else None
                entry[iou] = _counts(e) if isinstance(e, dict) else {"precision": None, "recall": None, "ap": None}
                entry[iou]["paper"] = paper.TABLE1.get(name, {}).get(iou)
        else:
            e = ev if isinstance(ev, dict) else {}
            entry.update({"precision": e.get("precision"), "recall": e.get("recall"),
                          "tp": e.get("tp"), "fp": e.get("fp"), "fn": e.get("fn")})
            entry.update({k: v for k, v in e.items() if k not in entry})
        entry["evaluated"] = isinstance(ev, dict) and bool(ev)
        if not entry["evaluated"]:
            entry["evaluation_reason"] = "no per-frame truth (FrameTruth) in the input: " + has_truth_reason
        for key in ("fps", "layers", "parameters", "frames", "detections", "processing_ms"):
            entry[key] = m.get(key)
        entry.update({k: v for k, v in m.items() if k not in entry and k not in ("evaluation", "ran")})
        if name in paper.TABLE1:
            ref = paper.TABLE1[name]
            entry["paper"] = {k: v for k, v in ref.items() if k not in IOU_KEYS}
        out[name] = entry
    return out


# --- trees and height --------------------------------------------------------------------------
def _truth_of(tree):
    """The tree's matched true tree (a dict), or None."""
    t = tree.get("truth")
    return t if isinstance(t, dict) else None


def _trees_from_csv(trees_csv, truths):
    """scout_and_map's localised trees as perception-less tree entries (positions only), each with
    its matched true tree (full record from mission.json when it has that id)."""
    by_id = {t.get("id"): t for t in truths}
    out = []
    for r in trees_csv:
        truth = None
        if r.get("truth_id") is not None:
            truth = dict(by_id.get(r["truth_id"]) or {"id": r["truth_id"], "x": r.get("truth_x"),
                                                          "y": r.get("truth_y")})
        out.append({"id": r.get("id"), "row": r.get("row"), "x": r["x"], "y": r["y"], "truth": truth})
    return out


def build_trees(perception, mission, trees_csv=None):
    """Per-tree estimates, one entry per estimated tree, then every true tree no estimate matched
    ("estimated": false). Positions from perception.json, else from scout_and_map's trees.csv.
    Heights in m; error_cm = estimate - truth (signed, cm)."""
    truths = [t for t in ((mission or {}).get("truth") or []) if isinstance(t, dict)]
    trees_in = [t for t in ((perception or {}).get("trees") or []) if isinstance(t, dict)]
    position_source = "perception.json"
    if not trees_in and trees_csv:
        trees_in, position_source = _trees_from_csv(trees_csv, truths), "trees.csv"
    out = []
    matched_truth_ids = set()
    for t in trees_in:
        truth = _truth_of(t)
        if truth is not None and truth.get("id") is not None:
            matched_truth_ids.add(truth.get("id"))
        entry = {"id": t.get("id"), "row": t.get("row"), "x": _num(t.get("x")), "y": _num(t.get("y")),
                 "estimated": True, "position_source": position_source, "truth": truth}
        if truth is not None and entry["x"] is not None and entry["y"] is not None \
                and _num(truth.get("x")) is not None and _num(truth.get("y")) is not None:
            entry["position_error_m"] = math.hypot(entry["x"] - float(truth["x"]), entry["y"] - float(truth["y"]))
        else:
            entry["position_error_m"] = None
        for quantity in QUANTITIES:
            per_method = {}
            for method, est in (t.get(quantity) or {}).items():
                if not isinstance(est, dict):
                    continue
                e = {"mean": _num(est.get("mean")), "std": _num(est.get("std")), "n": est.get("n") or 0}
                true_value = _num(truth.get(quantity)) if truth else None
                e["error_cm"] = (100.0 * (e["mean"] - true_value)
                                 if e["mean"] is not None and true_value is not None and e["n"] else None)
                for extra in ("stem_views", "sides"):      # PCP: trunk views of the stem alone, crown's sides
                    if isinstance(est.get(extra), int):
                        e[extra] = est[extra]
                per_method[method] = e
            entry[quantity] = per_method
        out.append(entry)
    for t in truths:
        if t.get("id") in matched_truth_ids:
            continue
        out.append({"id": None, "row": None, "x": None, "y": None, "estimated": False, "position_source": None,
                    "truth": {k: t.get(k) for k in ("id", "row", "x", "y", "height", "trunk_diameter",
                                                    "crown_width")},
                    "position_error_m": None, "height": {}, "trunk_diameter": {}, "crown_width": {}})
    return out


# Table 2 scores a tree only when the method saw it in at least this many frames: the paper used
# "frames where each tree appears more than once" (section 8.1); fusion/height_table.py agrees.
MIN_VIEWS = 2
STAT_KEYS = ("mean_error_cm", "std_cm", "bias_cm", "rmse_cm", "max_error_cm")


def height_stats(errors_cm):
    """Table 2's figures from signed per-tree errors (cm): mean and standard deviation (ddof 1, as
    fusion/height_table.py) of the absolute errors, plus bias (signed mean), RMSE, largest error."""
    if not errors_cm:
        return {k: None for k in STAT_KEYS}
    e = np.asarray(errors_cm, dtype=float)
    a = np.abs(e)
    return {"mean_error_cm": float(a.mean()), "std_cm": float(a.std(ddof=1)) if len(a) > 1 else None,
            "bias_cm": float(e.mean()), "rmse_cm": float(np.sqrt((e ** 2).mean())), "max_error_cm": float(a.max())}


def _from_perception(given):
    """Table 2's figures as tree_fusion computed them (perception.json "height"), per_tree aside."""
    entry = {k: given.get(k) for k in STAT_KEYS}
    per_tree = [p for p in given.get("per_tree") or [] if isinstance(p, dict) and _num(p.get("error_cm")) is not None]
    if entry["max_error_cm"] is None and per_tree:
        entry["max_error_cm"] = max(abs(float(p["error_cm"])) for p in per_tree)
    entry.update({k: v for k, v in given.items() if k not in entry and k not in ("per_tree", "ran")})
    entry["source"] = "perception.json"
    return entry


def build_height(perception, trees, detection, quantity="height"):
    """Table 2 per method (or the same for trunk_diameter, crown_width): perception.json's figures
    when it gives them, else computed here from the per-tree estimates against truth (trees seen in
    MIN_VIEWS frames or more). trees_detected: true trees the method estimated at least once;
    trees_total: true trees with that quantity known."""
    given = (perception or {}).get(quantity) or {}
    measured = set(given)
    for t in trees:
        measured |= set(t.get(quantity) or {})
    # Height: every method has a Table 2 row (did-not-run ones say why); trunk, crown: those measured.
    methods = measured | {m for m, d in detection.items() if d.get("ran")} | set(METHODS) \
        if quantity == "height" else measured
    truth_total = sum(1 for t in trees if _num((t.get("truth") or {}).get(quantity)) is not None)
    out = {}
    for method in ordered(methods):
        det = detection.get(method)
        if det is not None and det.get("ran") is False:
            out[method] = not_ran(det.get("reason"))
            continue
        errors, estimated, detected = [], 0, 0
        for t in trees:
            est = (t.get(quantity) or {}).get(method)
            if not est or not est.get("n") or est.get("mean") is None:
                continue
            estimated += 1
            if _num((t.get("truth") or {}).get(quantity)) is not None:
                detected += 1
                if est.get("error_cm") is not None and est["n"] >= MIN_VIEWS:
                    errors.append(est["error_cm"])
        entry = {"ran": True}
        g = given.get(method)
        if isinstance(g, dict) and g.get("ran") is not False and truth_total:
            entry.update(_from_perception(g))
        elif truth_total:
            entry.update(height_stats(errors))
            entry.update({"trees_detected": detected, "trees_scored": len(errors), "source": "trees"})
        else:
            entry.update({k: None for k in STAT_KEYS})
            entry.update({"trees_detected": None, "evaluated": False, "reason": NO_TRUTH})
        entry["trees_total"] = truth_total or None
        entry["trees_estimated"] = estimated
        if quantity == "height" and method in paper.TABLE2:
            entry["paper"] = paper.TABLE2[method]
        out[method] = entry
    return out


PERCEPTION_SECTIONS = ("source", "machine", "methods", "trees", "examples") + QUANTITIES


def build_perception_extras(perception):
    """What else tree_fusion reports (map_used, gated_frames, trees_seen, its config...)."""
    if not perception:
        return not_ran(NO_PERCEPTION)
    out = {"ran": True}
    out.update({k: v for k, v in perception.items() if k not in PERCEPTION_SECTIONS})
    return out


def build_examples(perception):
    return [dict(e) for e in ((perception or {}).get("examples") or []) if isinstance(e, dict)]


def build_camera_pose(playback, mission):
    """How the detections were placed in the map: the mission's or a bag's tf, or a fixed camera
    (a bag without tf: positions relative to the camera, playback.json's fixed_camera)."""
    fixed = (playback or {}).get("fixed_camera")
    if fixed:
        return {"source": "fixed camera", "fixed_camera": fixed}
    if playback is not None:
        return {"source": "the bag's tf"}
    return {"source": "the mission's tf" if mission else None}


def build_detector_profile(playback, perception):
    """A played bag's YOLO detections against the score profile of the weights' validation split
    (orchard_yolo.score_profile): {method, weights, run, validation, note}; None without a bag or
    without a YOLO that ran."""
    if not playback:
        return None
    from orchard_yolo.darknet_cfg import default_weights
    from orchard_yolo.score_profile import load_profile, out_of_distribution, score_profile
    ran = [m for m in ("yolov3", "yolov3-tiny") if (((perception or {}).get("methods") or {}).get(m) or {}).get("ran")]
    if not ran:
        return None
    method = ran[0]
    weights = (playback.get("config") or {}).get("yolo_weights") or default_weights(method)
    reference = load_profile(weights) if weights else None
    frames = (playback.get("detections") or {}).get("yolo") or []
    scores = [[d.get("confidence") for d in f.get("detections") or [] if isinstance(d, dict)]
              for f in frames if isinstance(f, dict)]
    run = score_profile(scores, reference["conf_threshold"] if reference else 0.0)
    return {"method": method, "weights": os.path.basename(weights) if weights else None, "run": run,
            "validation": reference, "note": out_of_distribution(run, reference, label(method))}


def build_report(inputs, now=None):
    """report.json's dict (without the "plots" and "files" keys, which the writer adds)."""
    mission, localisation, perception = inputs.get("mission"), inputs.get("localisation"), inputs.get("perception")
    detection = build_detection(perception)
    trees = build_trees(perception, mission, inputs.get("trees_csv"))
    now = now or datetime.datetime.now(datetime.timezone.utc)
    report = {
        "report_version": REPORT_VERSION,
        "generated_utc": now.strftime("%Y-%m-%dT%H:%M:%SZ"),
        "inputs": {name: name not in inputs.get("missing", []) for name in ("mission.json", "localisation.json",
                                                                             "perception.json")},
        "source": (perception or {}).get("source") or ("live" if mission else None),
        "machine": machine.describe((perception or {}).get("machine")),
        "world": build_world(mission, localisation),
        "mission": build_mission(mission),
        "localisation": build_localisation(localisation or (mission or {}).get("localisation")),
        "detection": detection,
        "height": build_height(perception, trees, detection),
        "dendrometry": {q: build_height(perception, trees, detection, q) for q in ("trunk_diameter", "crown_width")},
        "perception": build_perception_extras(perception),
        "camera_pose": build_camera_pose(inputs.get("playback"), mission),
        "detector_profile": build_detector_profile(inputs.get("playback"), perception),
        "trees": trees,
        "examples": build_examples(perception),
        "paper": paper.reference(),
    }
    return _finite(report)
