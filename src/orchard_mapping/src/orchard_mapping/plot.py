"""Top view PNG of a scout-and-map run: occupied voxels, estimated vs true centres, rows, waypoints.

ROS-free (matplotlib's Agg backend, no display needed).
"""
import math

import numpy as np
from orchard_plumbing import atomic_io


def top_view_png(path, voxels=None, estimates=(), truths=(), row_lines=(), scouting=(), collection=(),
                 lane=(), title="", zoom=None, ground_z_max=0.6):
    """Writes the figure to path.

    voxels: (N, 3) occupied voxel centres (map frame); estimates / truths: objects with x, y (and
    row); row_lines: [((x0, y0), (x1, y1))]; scouting / lane: [(x, y)] in flying order;
    collection: [(x, y, yaw)] in flying order. zoom: optional (xmin, xmax, ymin, ymax).
    Voxels below ground_z_max (ground, vegetation, trunks: what the localisation removes) are grey.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10, 9), dpi=120)
    if voxels is not None and len(voxels):
        v = np.asarray(voxels, dtype=float)
        low = v[:, 2] < ground_z_max
        ax.scatter(v[low, 0], v[low, 1], c="0.85", s=0.3, marker="s", linewidths=0, rasterized=True)
        high = v[~low]
        if len(high):
            order = np.argsort(high[:, 2])  # higher voxels drawn last, on top
            sc = ax.scatter(high[order, 0], high[order, 1], c=high[order, 2], s=0.8, cmap="viridis", marker="s",
                            linewidths=0, rasterized=True)
            fig.colorbar(sc, ax=ax, shrink=0.7, label="occupied voxel height (m), above %.2f m" % ground_z_max)
    for (x0, y0), (x1, y1) in row_lines:
        ax.plot([x0, x1], [y0, y1], "-", color="tab:blue", lw=1.0, alpha=0.8)
    if len(scouting):
        s = np.asarray(scouting, dtype=float)
        ax.plot(s[:, 0], s[:, 1], "-", color="0.55", lw=0.6, label="scouting path (%d waypoints)" % len(s))
        ax.plot(s[:, 0], s[:, 1], ".", color="0.45", ms=2)
    if len(lane):
        s = np.asarray(lane, dtype=float)
        ax.plot(s[:, 0], s[:, 1], "--", color="tab:purple", lw=0.8, label="lane pass")
    if len(collection):
        c = np.asarray(collection, dtype=float)
        ax.quiver(c[:, 0], c[:, 1], np.cos(c[:, 2]), np.sin(c[:, 2]), color="tab:orange", scale=40,
                  width=0.003, label="data-collection waypoints (%d)" % len(c))
        ax.plot(c[:, 0], c[:, 1], "-", color="tab:orange", lw=0.5, alpha=0.6)
    if len(truths):
        ax.plot([t.x for t in truths], [t.y for t in truths], "o", mfc="none", mec="red", ms=7,
                label="true stems (%d)" % len(truths))
    if len(estimates):
        ax.plot([t.x for t in estimates], [t.y for t in estimates], "x", color="black", ms=6,
                label="estimated centres (%d)" % len(estimates))
        for t in estimates:
            ax.annotate("%d/r%d" % (t.id, t.row), (t.x, t.y), xytext=(4, 4), textcoords="offset points",
                        fontsize=6)
    ax.set_aspect("equal")
    ax.set_xlabel("map x (m)")
    ax.set_ylabel("map y (m)")
    if zoom is not None:
        ax.set_xlim(zoom[0], zoom[1])
        ax.set_ylim(zoom[2], zoom[3])
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.legend(loc="upper left", fontsize=7, framealpha=0.8)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    try:
        atomic_io.write_with(path, fig.savefig)
    finally:
        plt.close(fig)


def row_lines_from(trees, direction):
    """Segments through each row's trees along the estimated row direction (radians)."""
    ca, sa = math.cos(direction), math.sin(direction)
    rows = {}
    for t in trees:
        rows.setdefault(t.row, []).append(t)
    lines = []
    for members in rows.values():
        along = [t.x * ca + t.y * sa for t in members]
        across = float(np.mean([-t.x * sa + t.y * ca for t in members]))
        s0, s1 = min(along), max(along)
        lines.append(((s0 * ca - across * sa, s0 * sa + across * ca), (s1 * ca - across * sa, s1 * sa + across * ca)))
    return lines
