"""perception.json (the schema of /work/notes/contracts.md, plus a few keys) and its atomic write.

FPS of a method = 1 / mean ``processing_time`` of its TreeDetectionArrays (the detector's own wall
time per frame, so a method that was idle between frames is not flattered, nor one that waited for
the CPU behind the other penalised by the waiting); the fused detector's time is the sum of its
PCP and YOLO frames' times (it needs both). A method that did not run is ``{"ran": false,
"reason": ...}``, never zeros. NaN is written as null (JSON has no NaN).
"""
import math

from orchard_plumbing import atomic_io
from orchard_plumbing.cpu import cpu_name
from .height_table import height_table

YOLO_MODELS = ("yolov3-tiny", "yolov3")


def clean(x):
    """The document with NaN / inf as None and NumPy scalars as Python numbers."""
    if isinstance(x, dict):
        return {str(k): clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [clean(v) for v in x]
    if hasattr(x, "item") and not isinstance(x, (str, bytes)):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def build(session, source="live", yolo_info=None, examples=(), machine=None, reasons=None):
    """The perception.json dict of a FusionSession.

    yolo_info: {model: {"layers", "parameters", ...}} (orchard_yolo's model summary);
    examples: [{"file", "stamp", "methods"}]; reasons: {method: why it did not run}."""
    reasons = dict(reasons or {})
    has_truth = session.truth_trees is not None
    has_frames = bool(session.truth_frames) or any(s.frames for s in session.scores.values())
    methods = {}
    pcp = session.stats.get("pcp")
    if pcp and pcp.frames:
        methods["pcp"] = pcp.summary()
        if has_truth and session.scores["pcp"].frames:
            methods["pcp"]["evaluation"] = session.scores["pcp"].summary()
    else:
        methods["pcp"] = dict(ran=False, reason=reasons.get("pcp", "no /pcp/detections frame received"))
    for m in sorted(set(YOLO_MODELS) | set(session.yolo_methods)):
        st = session.stats.get(m)
        if st and st.frames:
            methods[m] = st.summary()
            methods[m].update((yolo_info or {}).get(m, {}))
            if m in session.yolo_scores:
                methods[m]["evaluation"] = session.yolo_scores[m].summary()
        else:
            methods[m] = dict(ran=False, reason=reasons.get(m, "no /yolo/detections frame with method %s" % m))
    fused = session.stats.get("fused")
    if fused and fused.frames:
        methods["fused"] = fused.summary()
        methods["fused"]["unpaired_pcp_frames"] = session.unpaired_pcp
        if has_truth and session.scores["fused"].frames:
            methods["fused"]["evaluation"] = session.scores["fused"].summary()
    else:
        methods["fused"] = dict(ran=False, reason=reasons.get(
            "fused", "no PCP frame had a YOLO frame within %.3f s" % session.cfg.fused_pair_max_dt))
    trees = session.trees()
    doc = dict(source=source, machine=machine or cpu_name(), methods=methods, trees=trees,
               examples=list(examples), gated_frames=session.gated_frames,
               config=session.cfg.as_dict(), map_used=bool(session.map_trees))
    if has_truth:
        ran = [m for m in ["pcp"] + sorted(session.yolo_methods) if methods.get(m, {}).get("ran")]
        names = ran + ["%s/%s" % (m, "depth" if session.cfg.fusion_yolo_height == "paper" else "paper")
                       for m in sorted(session.yolo_methods) if methods.get(m, {}).get("ran")]
        if methods["fused"].get("ran"):
            names.append("fused")
        # Seen (table 2's "frames where each tree appears"), in the view each method scores in
        # (frame_eval): PCP and fused by the depth rule when their frames had a pose, YOLO by the colour one.
        depth_names = [n for n in names if n in ("pcp", "fused")]
        colour_names = [n for n in names if n not in depth_names]
        seen = dict(session.seen) if has_frames else None
        seen_depth = dict(session.seen_depth) if has_frames and session.depth_rule_frames else seen
        for key in ("height", "trunk_diameter", "crown_width"):
            doc[key] = height_table(trees, colour_names, seen, session.cfg.evaluation_min_seen, key)
            doc[key].update(height_table(trees, depth_names, seen_depth, session.cfg.evaluation_min_seen, key))
            doc[key] = {n: doc[key][n] for n in names}
        doc["trees_seen"] = {str(k): v for k, v in sorted(session.seen.items())}
        doc["trees_seen_depth"] = {str(k): v for k, v in sorted(session.seen_depth.items())}
        doc["truth_frames"] = dict(session.truth_counts)
    return clean(doc)


def write_atomic(path, data):
    """Writes bytes, or a document as strict JSON, to path atomically."""
    if isinstance(data, bytes):
        atomic_io.write_bytes(path, data)
    else:
        atomic_io.write_json(path, data)
