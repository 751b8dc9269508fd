"""Localisation against ground truth (DESIGN.md evaluation protocol, the paper's section 8): ROS-free.

Estimated tree centres are matched one to one with the true stems by the assignment that
minimises the total distance (Hungarian), a pair farther apart than ``match_distance`` not
counting as a match. Then:

* found: matched trees; missed: true trees without a match; spurious: estimates without one;
* max_deviation_m / mean_deviation_m: horizontal (X, Y) distance of the matched pairs; the
  paper's figure (0.05 m) is a maximum over both coordinates, so max_abs_dx_m / max_abs_dy_m are
  given too;
* rows: the estimated rows are right when every estimated row holds trees of one true row only
  and no two estimated rows share a true row (row ids may differ: the row direction is
  estimated up to its sign).
"""
import csv
import io
import json
import math
from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np
from scipy.optimize import linear_sum_assignment

from orchard_plumbing import atomic_io


@dataclass
class TreeXY:
    """A tree reduced to what the evaluation needs."""
    id: int
    x: float
    y: float
    row: int = -1
    height: float = float("nan")
    crown_width: float = float("nan")


@dataclass
class Match:
    estimate: int          # index into the estimates
    truth: int             # index into the truths
    dx: float
    dy: float

    @property
    def deviation(self):
        return math.hypot(self.dx, self.dy)


@dataclass
class LocalisationResult:
    found: int
    missed: int
    spurious: int
    max_deviation_m: Optional[float]
    mean_deviation_m: Optional[float]
    max_abs_dx_m: Optional[float]
    max_abs_dy_m: Optional[float]
    rows_estimated: int
    rows_true: int
    rows_correct: bool
    trees_in_wrong_row: int
    matches: List[Match] = field(default_factory=list)

    def to_dict(self):
        """The report's `localisation` keys (DESIGN.md) first, then the extras."""
        return {
            "found": self.found, "missed": self.missed, "spurious": self.spurious,
            "max_deviation_m": self.max_deviation_m, "mean_deviation_m": self.mean_deviation_m,
            "max_abs_dx_m": self.max_abs_dx_m, "max_abs_dy_m": self.max_abs_dy_m,
            "rows_estimated": self.rows_estimated, "rows_true": self.rows_true,
            "rows_correct": self.rows_correct, "trees_in_wrong_row": self.trees_in_wrong_row,
        }


def match_trees(estimates, truths, match_distance):
    """One-to-one matches (Hungarian on the XY distances), pairs within match_distance only."""
    if match_distance <= 0 or not math.isfinite(match_distance):
        raise ValueError("match_distance = %r m must be a positive number" % (match_distance,))
    if not estimates or not truths:
        return []
    E = np.array([[t.x, t.y] for t in estimates], dtype=float)
    T = np.array([[t.x, t.y] for t in truths], dtype=float)
    D = np.hypot(E[:, None, 0] - T[None, :, 0], E[:, None, 1] - T[None, :, 1])
    # Pairs beyond the gate get a cost no valid assignment would pick over leaving them unmatched.
    big = 1e6
    rows, cols = linear_sum_assignment(np.where(D <= match_distance, D, big))
    return [Match(int(r), int(c), float(E[r, 0] - T[c, 0]), float(E[r, 1] - T[c, 1]))
            for r, c in zip(rows, cols) if D[r, c] <= match_distance]


def evaluate(estimates, truths, match_distance=0.75):
    """LocalisationResult of estimated trees (TreeXY list) against the true ones."""
    matches = match_trees(estimates, truths, match_distance)
    dev = [m.deviation for m in matches]
    # Rows: the true rows of the trees in each estimated row.
    true_rows_of = {}
    for m in matches:
        true_rows_of.setdefault(estimates[m.estimate].row, []).append(truths[m.truth].row)
    wrong = 0
    claimed = {}
    for est_row, true_rows in true_rows_of.items():
        values, counts = np.unique(true_rows, return_counts=True)
        major = int(values[np.argmax(counts)])
        wrong += len(true_rows) - int(counts.max())
        claimed.setdefault(major, []).append(est_row)
    split_rows = sum(len(v) - 1 for v in claimed.values())
    rows_true = len({t.row for t in truths})
    rows_est = len({t.row for t in estimates})
    return LocalisationResult(
        found=len(matches), missed=len(truths) - len(matches), spurious=len(estimates) - len(matches),
        max_deviation_m=max(dev) if dev else None,
        mean_deviation_m=float(np.mean(dev)) if dev else None,
        max_abs_dx_m=max(abs(m.dx) for m in matches) if matches else None,
        max_abs_dy_m=max(abs(m.dy) for m in matches) if matches else None,
        rows_estimated=rows_est, rows_true=rows_true,
        rows_correct=(wrong == 0 and split_rows == 0 and rows_est == rows_true and len(matches) > 0),
        trees_in_wrong_row=wrong, matches=matches)


def meets_paper(result, max_deviation=0.05):
    """Every tree found, none spurious, rows right, max deviation within the paper's 0.05 m."""
    return (result.missed == 0 and result.spurious == 0 and result.rows_correct
            and result.max_deviation_m is not None and result.max_deviation_m <= max_deviation)


# --- files ------------------------------------------------------------------------------------
def _atomic_write(path, write):
    """Text written by write(file) lands in path atomically (orchard_plumbing.atomic_io)."""
    text = io.StringIO(newline="")
    write(text)
    atomic_io.write_text(path, text.getvalue())


TREES_CSV_COLUMNS = ["id", "row", "x", "y", "height", "crown_width", "truth_id", "truth_row", "truth_x",
                     "truth_y", "dx", "dy", "deviation"]


def write_trees_csv(path, estimates, truths, result):
    """One line per estimated tree (with its matched true tree, if any), then the missed trees."""
    by_estimate = {m.estimate: m for m in result.matches}
    matched_truths = {m.truth for m in result.matches}

    def fmt(v):
        return "" if v is None or (isinstance(v, float) and not math.isfinite(v)) else (
            "%.4f" % v if isinstance(v, float) else str(v))

    def write(f):
        w = csv.writer(f)
        w.writerow(TREES_CSV_COLUMNS)
        for i, e in enumerate(estimates):
            m = by_estimate.get(i)
            t = truths[m.truth] if m else None
            w.writerow([fmt(e.id), fmt(e.row), fmt(e.x), fmt(e.y), fmt(e.height), fmt(e.crown_width),
                        fmt(t.id if t else None), fmt(t.row if t else None), fmt(t.x if t else None),
                        fmt(t.y if t else None), fmt(m.dx if m else None), fmt(m.dy if m else None),
                        fmt(m.deviation if m else None)])
        for j, t in enumerate(truths):
            if j not in matched_truths:
                w.writerow(["", "", "", "", "", "", t.id, t.row, fmt(t.x), fmt(t.y), "", "", ""])
    _atomic_write(path, write)


def write_json(path, data):
    def write(f):
        json.dump(data, f, indent=2, sort_keys=False, allow_nan=False, default=_json_default)
        f.write("\n")
    _atomic_write(path, write)


def _json_default(value):
    if isinstance(value, (np.floating,)):
        return float(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    raise TypeError("not JSON serialisable: %r" % (value,))


def finite_or_none(value):
    """JSON has no NaN: unknown numbers are null."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None
