"""Top view of a mission (ROS-free, matplotlib Agg): occupied voxels, true and estimated trees,
the scouting path (planned and flown), the lane pass, the planned between-row paths, the flown
collection path and the data-collection waypoints by status."""
import math

import numpy as np
from orchard_plumbing import atomic_io


def mission_top_view(path, record, scout=None, voxels=None, ground_z_max=0.6):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10, 9), dpi=120)
    if voxels is not None and len(voxels):
        v = np.asarray(voxels, dtype=float)
        high = v[v[:, 2] >= ground_z_max]
        ax.scatter(v[v[:, 2] < ground_z_max, 0], v[v[:, 2] < ground_z_max, 1], c="0.88", s=0.3, marker="s",
                   linewidths=0, rasterized=True)
        if len(high):
            order = np.argsort(high[:, 2])
            sc = ax.scatter(high[order, 0], high[order, 1], c=high[order, 2], s=0.8, cmap="Greens", marker="s",
                            linewidths=0, rasterized=True, alpha=0.6)
            fig.colorbar(sc, ax=ax, shrink=0.6, label="occupied voxel height (m)")

    def line(points, style, color, label, lw=0.8):
        if len(points):
            p = np.asarray(points, dtype=float)
            ax.plot(p[:, 0], p[:, 1], style, color=color, lw=lw, label=label)

    if scout is not None and scout.scouting_waypoints:
        line([(w.x, w.y) for w in scout.scouting_waypoints], ":", "0.6",
             "scouting plan (%d waypoints)" % len(scout.scouting_waypoints), 0.6)
    line(record.paths["scouting"], "-", "0.35", "scouting flown (%.0f m)" % record.path_length["scouting"], 0.6)
    line(record.paths["lane_pass"], "-", "tab:purple", "lane pass flown (%.0f m)" % record.path_length["lane_pass"], 0.6)
    for k, seg in enumerate(record.planned_paths):
        line(seg, "--", "tab:blue", "planned between-row paths (%d)" % len(record.planned_paths) if k == 0 else None, 1.2)
    line(record.paths["collection"], "-", "tab:orange",
         "collection flown (%.0f m)" % record.path_length["collection"], 1.0)
    colours = {"visited": "tab:green", "skipped": "tab:red", "failed": "black", "pending": "0.5"}
    for status, colour in colours.items():
        wps = [w for w in record.waypoints if w.status == status]
        if wps:
            ax.quiver([w.pose.x for w in wps], [w.pose.y for w in wps], [math.cos(w.pose.yaw) for w in wps],
                      [math.sin(w.pose.yaw) for w in wps], color=colour, scale=35, width=0.004,
                      label="waypoints %s (%d)" % (status, len(wps)))
    if record.truth:
        ax.plot([t["x"] for t in record.truth], [t["y"] for t in record.truth], "o", mfc="none", mec="red", ms=8,
                label="true trees (%d)" % len(record.truth))
    if scout is not None and scout.trees:
        ax.plot([t.x for t in scout.trees], [t.y for t in scout.trees], "x", color="black", ms=6,
                label="estimated trees (%d)" % len(scout.trees))
        for t in scout.trees:
            ax.annotate(str(t.id), (t.x, t.y), xytext=(4, 4), textcoords="offset points", fontsize=6)
    m = record.to_dict()["mission"]
    ax.set_title("mission: %s, %d visited, %d skipped, %d failed, %d collisions"
                 % ("finished" if m["finished"] else "stopped in %s" % m["stopped_in"], m["visited_waypoints"],
                    m["skipped_waypoints"], m["failed_waypoints"], m["collisions"]), fontsize=9)
    ax.set_aspect("equal")
    ax.set_xlabel("map x (m)")
    ax.set_ylabel("map y (m)")
    ax.grid(True, lw=0.3, alpha=0.5)
    # Below the axes: inside, the legend hides trees in the corner.
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=3, fontsize=7, framealpha=0.8)
    fig.tight_layout()
    try:
        atomic_io.write_with(path, fig.savefig)
    finally:
        plt.close(fig)
