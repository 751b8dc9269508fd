"""report_trees.csv: one row per tree (estimated trees, then true trees nobody found) for
spreadsheets and farm tools. Lengths in m, errors in cm; an empty cell is an unknown value."""
import csv
import io

from .build import QUANTITIES
from .methods import METHODS, ordered

BASE_COLUMNS = ["id", "row", "x", "y", "estimated", "position_source", "truth_id", "truth_row", "truth_x",
                "truth_y", "truth_height", "truth_trunk_diameter", "truth_crown_width", "position_error_m"]


def method_columns(trees):
    """Every known method always (stable columns), plus any other method found in the trees."""
    seen = {m for t in trees for q in QUANTITIES for m in (t.get(q) or {})}
    methods = ordered(seen | set(METHODS))
    cols = []
    for q in QUANTITIES:
        for m in methods:
            cols += [(q, m, "mean"), (q, m, "n"), (q, m, "std"), (q, m, "error_cm")]
    cols.append(STEM_VIEWS)
    return cols


# how many of PCP's trunk diameter views saw the stem alone (the tree not whole there)
STEM_VIEWS = ("trunk_diameter", "pcp", "stem_views")


def _fmt(v):
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "%.4f" % v
    return str(v)


def column_name(q, m, field):
    return "%s_%s" % (q, m) if field == "mean" else "%s_%s_%s" % (q, m, field)


def render(trees):
    cols = method_columns(trees)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(BASE_COLUMNS + [column_name(*c) for c in cols])
    for t in trees:
        truth = t.get("truth") or {}
        row = [t.get("id"), t.get("row"), t.get("x"), t.get("y"), t.get("estimated"), t.get("position_source"),
               truth.get("id"), truth.get("row"), truth.get("x"), truth.get("y"), truth.get("height"),
               truth.get("trunk_diameter"), truth.get("crown_width"), t.get("position_error_m")]
        for q, m, field in cols:
            e = (t.get(q) or {}).get(m) or {}
            row.append(e.get(field) if e.get("n") or field == "n" and e else None)
        w.writerow([_fmt(v) for v in row])
    return buf.getvalue()
