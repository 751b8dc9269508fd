"""The report's tables as plain rows of text, rendered alike by markdown.py and html.py.

Table 1 and Table 2 follow the paper's layout (section 8.2) with the paper's figure in the column
beside ours. A missing figure prints as an em dash, never as 0."""
import math

from .methods import BOX_METHODS, label, ordered
from .paper import IOU_KEYS

DASH = "\u2014"


class Table:
    def __init__(self, title, header, rows, notes=()):
        self.title, self.header, self.rows, self.notes = title, list(header), [list(r) for r in rows], list(notes)


def pct(v):
    return DASH if v is None else "%.2f %%" % (100.0 * v)


def num(v, fmt="%.2f"):
    if v is None:
        return DASH
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    return fmt % v


def count(v):
    """Parameter counts the way the paper prints them (8.6·10^6), exact below ten thousand."""
    if v is None:
        return DASH
    if abs(v) < 1e4:
        return "%d" % v
    exponent = int(math.floor(math.log10(abs(v))))
    return "%.3g·10^%d" % (v / 10.0 ** exponent, exponent)


def iou_label(key):
    return "IoU %s" % key.split("_")[1]


def table1(report):
    det = report["detection"]
    rows, notes = [], []
    for method in ordered(det):
        d = det[method]
        if not d.get("ran"):
            rows.append([label(method), "not run"] + [DASH] * 10)
            notes.append("%s did not run: %s" % (label(method), d.get("reason")))
            continue
        ref = d.get("paper") or {}
        if not d.get("evaluated"):
            notes.append("%s: %s" % (label(method), d.get("evaluation_reason")))
        common = [num(d.get("layers")), num(ref.get("layers")), count(d.get("parameters")),
                  count(ref.get("parameters")), num(d.get("fps")), num(ref.get("fps"), "%.1f")]
        if method in BOX_METHODS:
            for iou in IOU_KEYS:
                e = d.get(iou) or {}
                p = e.get("paper") or {}
                rows.append(["%s %s" % (label(method), iou_label(iou)), pct(e.get("precision")),
                             pct(p.get("precision")), pct(e.get("recall")), pct(p.get("recall")),
                             pct(e.get("ap"))] + common)
        else:
            rows.append([label(method), pct(d.get("precision")), pct(ref.get("precision")), pct(d.get("recall")),
                         pct(ref.get("recall")), DASH] + common)
    cpu = report.get("machine", {}).get("cpu")
    notes.append("FPS measured on: %s. The paper's on an RTX 3070 GPU (YOLO) and its PC (PCP)." % cpu)
    return Table("Table 1: tree detection (paper's Table 1 layout)",
                 ["Method", "Precision", "paper", "Recall", "paper", "AP", "Layers", "paper", "Parameters",
                  "paper", "FPS (here)", "paper"], rows, notes)


def table2(report):
    rows, notes = [], []
    h = report["height"]
    for method in ordered(h):
        d = h[method]
        if not d.get("ran"):
            rows.append([label(method), "not run"] + [DASH] * 5)
            notes.append("%s did not run: %s" % (label(method), d.get("reason")))
            continue
        ref = d.get("paper") or {}
        detected = DASH if d.get("trees_detected") is None else "%d / %s" % (
            d["trees_detected"], d.get("trees_total") if d.get("trees_total") is not None else "?")
        paper_detected = DASH if not ref else "%d / %d" % (ref["trees_detected"], ref["trees_total"])
        rows.append([label(method), num(d.get("mean_error_cm")), num(ref.get("mean_error_cm"), "%.1f"),
                     num(d.get("std_cm")), num(ref.get("std_cm")), detected, paper_detected])
        if d.get("evaluated") is False:
            notes.append("%s: %s (%d trees estimated)" % (label(method), d.get("reason"), d.get("trees_estimated", 0)))
    notes.append("Mean error: mean over the trees seen in 2 or more frames of |per-tree mean height - true "
                 "height|; sigma: standard deviation of those errors. Trees detected: true trees the method "
                 "estimated at least once.")
    return Table("Table 2: tree height (paper's Table 2 layout)",
                 ["Method", "Mean error (cm)", "paper", "\u03c3 (cm)", "paper", "Trees detected", "paper"],
                 rows, notes)


def dendrometry_table(report):
    """Beyond the paper: trunk diameter and crown width against truth, per method that measured them."""
    rows = []
    names = {"trunk_diameter": "trunk diameter", "crown_width": "crown width"}
    for quantity, per_method in (report.get("dendrometry") or {}).items():
        for method in ordered(per_method):
            d = per_method[method]
            if not d.get("ran"):
                continue
            detected = DASH if d.get("trees_detected") is None else "%d / %s" % (
                d["trees_detected"], d.get("trees_total") if d.get("trees_total") is not None else "?")
            rows.append([names.get(quantity, quantity), label(method), num(d.get("mean_error_cm")),
                         num(d.get("std_cm")), num(d.get("bias_cm")), detected])
    notes = [] if rows else ["No trunk diameter or crown width estimate in perception.json."]
    return Table("Trunk diameter and crown width (beyond the paper)",
                 ["Quantity", "Method", "Mean error (cm)", "\u03c3 (cm)", "Bias (cm)", "Trees detected"], rows, notes)


def localisation_table(report):
    loc = report["localisation"]
    if not loc.get("ran"):
        return Table("Tree localisation (map)", ["Figure", "Value", "paper"], [], [loc.get("reason")])
    ref = loc.get("paper") or {}
    rows = [["trees found", num(loc.get("found")), num(ref.get("trees"))],
            ["trees missed", num(loc.get("missed")), DASH],
            ["spurious trees", num(loc.get("spurious")), DASH],
            ["max deviation (m)", num(loc.get("max_deviation_m"), "%.3f"), num(ref.get("max_deviation_m"), "%.2f")],
            ["mean deviation (m)", num(loc.get("mean_deviation_m"), "%.3f"), DASH],
            ["max |dx| (m)", num(loc.get("max_abs_dx_m"), "%.3f"), num(ref.get("max_deviation_m"), "%.2f")],
            ["max |dy| (m)", num(loc.get("max_abs_dy_m"), "%.3f"), num(ref.get("max_deviation_m"), "%.2f")],
            ["rows right", num(loc.get("rows_correct")), DASH]]
    return Table("Tree localisation (map)", ["Figure", "Value", "paper"], rows)


def mission_table(report):
    m = report["mission"]
    if not m.get("ran"):
        return Table("Mission", ["Figure", "Value"], [], [m.get("reason")])
    lengths = m.get("path_length_m") or {}
    wp = m.get("waypoints") or {}
    failed = m.get("failed_goals")
    rows = [["finished", num(m.get("finished"))]]
    if m.get("stopped_in") or m.get("reason"):
        rows.append(["stopped in", "%s: %s" % (m.get("stopped_in") or DASH, m.get("reason") or DASH)])
    rows += [["collisions", num(m.get("collisions"))],
             ["skipped waypoints", num(m.get("skipped_waypoints"))],
             ["failed goals", num(len(failed) if isinstance(failed, list) else failed)],
             ["collection waypoints visited", "%s / %s" % (wp.get("visited", DASH), wp.get("total", DASH))],
             ["flight time (sim, s)", num(m.get("flight_time_s"), "%.1f")],
             ["wall time (s)", num(m.get("wall_time_s"), "%.1f")],
             ["sim time (s)", num(m.get("sim_time_s"), "%.1f")],
             ["real-time factor", num(m.get("real_time_factor"))],
             ["scouting path (m)", num(lengths.get("scouting"), "%.1f")],
             ["collection path (m)", num(lengths.get("collection"), "%.1f")]]
    if lengths.get("lane_pass") is not None:
        rows.append(["lane pass path (m)", num(lengths.get("lane_pass"), "%.1f")])
    for method, h in sorted((m.get("perception") or {}).items()):
        if not isinstance(h, dict) or not h.get("ran"):
            continue
        text = "%s of %s frames answered" % (num(h.get("frames_answered")), num(h.get("frames_sent")))
        if h.get("stopped"):
            text += "; **stopped** after %s s (sim): %s" % (num(h.get("stopped_at_s"), "%.1f"),
                                                           h.get("stopped_reason") or DASH)
        rows.append(["%s (frames sent while recording)" % method.upper(), text])
    halt = m.get("recording")
    if isinstance(halt, dict):
        rows.append(["recording", "**halted** after %s s (sim): %s; %s" % (
            num(halt.get("at_s"), "%.1f"), halt.get("reason") or DASH, halt.get("bag") or DASH)])
    planning = m.get("planning") or {}
    if planning:
        rows.append(["planning (segments, retries, median / p95 ms)", "%s, %s, %s / %s" % (
            num(planning.get("segments")), num(planning.get("retries")), num(planning.get("median_ms"), "%.0f"),
            num(planning.get("p95_ms"), "%.0f"))])
    return Table("Mission", ["Figure", "Value"], rows)


def world_table(report):
    w = report["world"]
    if w.get("ran") is False:
        return Table("World", ["Figure", "Value"], [], [w.get("reason")])
    keys = ("rows", "trees_per_row", "row_spacing", "tree_spacing", "row_angle", "missing", "height_min",
            "height_max", "seed", "season", "day", "trees")
    return Table("World", ["Figure", "Value"],
                 [[k.replace("_", " "), DASH if w.get(k) is None else str(w.get(k))] for k in keys])


def trees_table(report):
    trees = report["trees"]
    methods = ordered({m for t in trees for m in (t.get("height") or {})})
    header = ["Tree", "Row", "x (m)", "y (m)", "True h (m)"] + ["%s h (m), n" % label(m) for m in methods] + \
             ["Position error (m)"]
    rows = []
    for t in trees:
        truth = t.get("truth") or {}
        cells = [num(t.get("id")) if t.get("estimated") else "missed (true %s)" % num(truth.get("id")),
                 num(t.get("row") if t.get("estimated") else truth.get("row")),
                 num(t.get("x") if t.get("estimated") else truth.get("x")),
                 num(t.get("y") if t.get("estimated") else truth.get("y")), num(truth.get("height"))]
        for m in methods:
            e = (t.get("height") or {}).get(m)
            cells.append(DASH if not e or e.get("mean") is None else "%.2f, %d" % (e["mean"], e.get("n") or 0))
        cells.append(num(t.get("position_error_m"), "%.3f"))
        rows.append(cells)
    return Table("Per-tree estimates", header, rows, trees_notes(report, trees))


def trees_notes(report, trees):
    """What a reader must know to read the per-tree figures right."""
    notes = []
    fixed = (report.get("camera_pose") or {}).get("fixed_camera")
    if fixed:
        notes.append("The bag has no tf to the map: positions are relative to a fixed camera %s m above the ground "
                     "(%s), not map positions; frames taken at different places land in one camera-relative "
                     "place, so two trees seen from two places may be counted as one." % (
                         num(fixed.get("height_m")), fixed.get("source") or DASH))
    yolo_only = [str(t.get("id")) for t in trees if t.get("estimated")
                 and ((t.get("height") or {}).get("fused") or {}).get("mean") is not None
                 and ((t.get("height") or {}).get("pcp") or {}).get("mean") is None]
    if yolo_only:
        notes.append("Fused heights of trees %s are YOLO's alone: PCP measured no height there." % ", ".join(yolo_only))
    profile_note = (report.get("detector_profile") or {}).get("note")
    if profile_note:
        notes.append(profile_note)
    return notes


def all_tables(report):
    return [table1(report), table2(report), dendrometry_table(report), localisation_table(report), mission_table(report),
            world_table(report), trees_table(report)]
