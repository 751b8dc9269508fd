"""The report's figures as PNG bytes (matplotlib's Agg canvas, no pyplot: no display, no global
state). Each function returns None when its inputs hold nothing to plot."""
import io

from .methods import label, ordered

COLOURS = {"pcp": "tab:orange", "yolov3-tiny": "tab:blue", "yolov3": "tab:purple", "fused": "tab:red"}
DPI = 100


def _figure(width, height):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(width, height), dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def _png(fig):
    buf = io.BytesIO()
    fig.savefig(buf, format="png", bbox_inches="tight")
    return buf.getvalue()


def _xy(path):
    pts = [p for p in (path or []) if isinstance(p, (list, tuple)) and len(p) >= 2]
    return [p[0] for p in pts], [p[1] for p in pts]


def top_view(trees, paths, fallback_estimates=None):
    """True trees (crown circles), estimated trees, scouting and collection flight paths (map frame)."""
    from matplotlib.patches import Circle
    truths = [t["truth"] for t in trees if t.get("truth") and t["truth"].get("x") is not None]
    estimates = [t for t in trees if t.get("estimated") and t.get("x") is not None]
    source = "perception"
    if not estimates and fallback_estimates:
        estimates, source = fallback_estimates, "scout_and_map"
    paths = paths or {}
    if not truths and not estimates and not any(paths.get(k) for k in ("scouting", "collection")):
        return None
    fig = _figure(9, 6.5)
    ax = fig.add_subplot(1, 1, 1)
    for i, seg in enumerate(paths.get("planned") or []):
        xs, ys = _xy(seg)
        ax.plot(xs, ys, ":", color="0.6", lw=0.8, label="planned segments" if i == 0 else None)
    for key, style in (("scouting", dict(color="tab:blue", lw=1.0)), ("lane_pass", dict(color="tab:cyan", lw=1.0)),
                       ("collection", dict(color="tab:red", lw=1.4))):
        xs, ys = _xy(paths.get(key))
        if xs:
            ax.plot(xs, ys, "-", label="%s flight (flown)" % key.replace("_", " "), **style)
    for t in truths:
        ax.add_patch(Circle((t["x"], t["y"]), max(float(t.get("crown_width") or 0.5), 0.2) / 2,
                            color="tab:green", alpha=0.35, lw=0))
    if truths:
        ax.plot([t["x"] for t in truths], [t["y"] for t in truths], "+", color="darkgreen", ms=9,
                label="true trees (crown)")
    if estimates:
        ax.plot([t["x"] for t in estimates], [t["y"] for t in estimates], "x", color="black", ms=7,
                label="estimated trees (%s)" % source)
        for t in estimates:
            ax.annotate(str(t.get("id")), (t["x"], t["y"]), xytext=(4, 4), textcoords="offset points", fontsize=7)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x east (m, map frame)")
    ax.set_ylabel("y north (m, map frame)")
    ax.set_title("Top view: trees and flight paths")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    return _png(fig)


def _height_pairs(trees, method):
    out = []
    for t in trees:
        e = (t.get("height") or {}).get(method)
        truth = t.get("truth") or {}
        if e and e.get("mean") is not None and e.get("n") and truth.get("height") is not None:
            out.append((t, float(truth["height"]), e["mean"], e.get("std") or 0.0))
    return out


def height_per_tree(trees):
    """Estimated vs true height: scatter with the y = x line, and per tree with one-sigma bars."""
    methods = ordered({m for t in trees for m in (t.get("height") or {})})
    pairs = {m: _height_pairs(trees, m) for m in methods}
    pairs = {m: p for m, p in pairs.items() if p}
    if not pairs:
        return None
    fig = _figure(12, 5)
    ax1, ax2 = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    lo = min(min(min(p[1], p[2]) for p in ps) for ps in pairs.values())
    hi = max(max(max(p[1], p[2]) for p in ps) for ps in pairs.values())
    ax1.plot([lo - 0.1, hi + 0.1], [lo - 0.1, hi + 0.1], "-", color="0.5", lw=1, label="estimate = truth")
    order = sorted({(p[0]["truth"].get("id"), p[1]) for ps in pairs.values() for p in ps},
                   key=lambda a: (a[0] is None, a[0]))
    index = {tid: i for i, (tid, _) in enumerate(order)}
    ax2.plot(range(len(order)), [h for _, h in order], "_", color="black", ms=14, mew=2, label="truth")
    offset = {m: (k - (len(pairs) - 1) / 2.0) * 0.15 for k, m in enumerate(pairs)}
    for m, ps in pairs.items():
        c = COLOURS.get(m)
        ax1.plot([p[1] for p in ps], [p[2] for p in ps], "o", ms=5, color=c, alpha=0.8, label=label(m))
        ax2.errorbar([index[p[0]["truth"].get("id")] + offset[m] for p in ps], [p[2] for p in ps],
                     yerr=[p[3] for p in ps], fmt="o", ms=4, color=c, capsize=2, label=label(m))
    ax1.set_xlabel("true height (m)")
    ax1.set_ylabel("estimated height (m)")
    ax1.set_title("Estimated vs true height per tree")
    ax1.set_aspect("equal", adjustable="datalim")
    ax2.set_xticks(range(len(order)))
    ax2.set_xticklabels([str(tid) for tid, _ in order], fontsize=7)
    ax2.set_xlabel("true tree id")
    ax2.set_ylabel("height (m): mean \u00b1 std over views")
    ax2.set_title("Height per tree and method")
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    return _png(fig)


def height_errors(trees):
    """Histogram of the per-tree height error (estimate - truth, cm) of each method."""
    errors = {}
    for t in trees:
        for m, e in (t.get("height") or {}).items():
            if e and e.get("error_cm") is not None:
                errors.setdefault(m, []).append(e["error_cm"])
    if not errors:
        return None
    import numpy as np
    from matplotlib.ticker import MaxNLocator
    allv = np.concatenate([np.asarray(v, dtype=float) for v in errors.values()])
    lo, hi = float(allv.min()), float(allv.max())
    if hi - lo < 1.0:
        lo, hi = lo - 1.0, hi + 1.0
    bins = np.linspace(lo, hi, 16)
    methods = ordered(errors)
    # One panel per method on a shared axis: overlaid histograms of a few trees are unreadable.
    fig = _figure(8, 1.2 + 1.6 * len(methods))
    axes = [fig.add_subplot(len(methods), 1, 1)]
    axes += [fig.add_subplot(len(methods), 1, k + 1, sharex=axes[0]) for k in range(1, len(methods))]
    for ax, m in zip(axes, methods):
        e = np.asarray(errors[m], dtype=float)
        ax.hist(e, bins=bins, color=COLOURS.get(m, "0.5"), alpha=0.8, edgecolor="black", lw=0.5)
        ax.axvline(0.0, color="0.4", lw=1)
        ax.set_ylabel("trees")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_title("%s: %d trees, mean |error| %.1f cm" % (label(m), len(e), float(np.abs(e).mean())),
                     fontsize=9)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("height error: estimate - truth (cm)")
    fig.suptitle("Height error per tree")
    fig.tight_layout()
    return _png(fig)


# (file name, caption, function of (trees, paths, fallback estimates))
FIGURES = (
    ("report_top_view.png", "Top view (map frame): true trees, estimated trees, scouting and collection flights",
     lambda trees, paths, fallback: top_view(trees, paths, fallback)),
    ("report_height.png", "Estimated vs true height per tree for each method",
     lambda trees, paths, fallback: height_per_tree(trees)),
    ("report_height_errors.png", "Height error histograms (estimate - truth, cm)",
     lambda trees, paths, fallback: height_errors(trees)),
)


def render_all(trees, paths, fallback_estimates=None):
    """[(file name, caption, PNG bytes)] of the figures that have data."""
    out = []
    for name, caption, make in FIGURES:
        png = make(trees, paths, fallback_estimates)
        if png is not None:
            out.append((name, caption, png))
    return out
