"""The short report of the demo flight: report.json (DESIGN.md keys that exist so far), report.md
and a top-view PNG of the world and the flown path."""
import os

from .report_io import atomic_write_text, write_json


def build_report(world, trees, mission, camera):
    """world: WorldConfig-like dict; trees: list of dicts (id, row, x, y, height); mission: dict
    of DESIGN.md's mission keys; camera: dict with frame counts. Methods that did not run are
    marked ran: false with the reason, never zeros."""
    not_built = "not built yet: this demo flies the scripted scouting pattern only"
    return {
        "world": {"rows": world["rows"], "trees_per_row": world["trees_per_row"],
                  "row_spacing": world["row_spacing"], "tree_spacing": world["tree_spacing"],
                  "seed": world["seed"], "season": world["season"], "trees": len(trees),
                  "row_angle": world.get("row_angle", 0.0), "day": world.get("day", 0)},
        "mission": mission,
        "camera": camera,
        "localisation": {"ran": False, "reason": not_built},
        "detection": {"ran": False, "reason": not_built},
        "height": {"ran": False, "reason": not_built},
    }


def plot_top_view(path, trees, flown_xy, planned_xy, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8, 6), dpi=100)
    if planned_xy:
        ax.plot(*zip(*planned_xy), "--", color="0.6", label="scripted waypoints")
    if flown_xy:
        ax.plot(*zip(*flown_xy), "-", color="tab:blue", lw=1.5, label="flown path (/odom)")
    for t in trees:
        ax.add_patch(plt.Circle((t["x"], t["y"]), max(t.get("crown_width", 0.5), 0.2) / 2,
                                color="tab:green", alpha=0.5))
        ax.annotate(str(t["id"]), (t["x"], t["y"]), ha="center", va="center", fontsize=8)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, map)")
    ax.set_ylabel("y (m, map)")
    ax.set_title(title)
    ax.legend(loc="best", fontsize=8)
    ax.grid(True, alpha=0.3)
    tmp = path + ".tmp.png"
    fig.savefig(tmp, bbox_inches="tight")
    plt.close(fig)
    os.replace(tmp, path)


def write_report(output, report, trees, flown_xy, planned_xy):
    os.makedirs(output, exist_ok=True)
    png = os.path.join(output, "top_view.png")
    plot_top_view(png, trees, flown_xy, planned_xy, "Demo flight: %d trees" % len(trees))
    write_json(os.path.join(output, "report.json"), report)
    m = report["mission"]
    lines = ["# OrchardScout demo flight", "",
             "Scripted scouting over the rows (the mission executive is not built yet).", "",
             "| | |", "|---|---|",
             "| world | %d rows x %d trees, seed %d, %s |" % (report["world"]["rows"], report["world"]["trees_per_row"],
                                                         report["world"]["seed"], report["world"]["season"]),
             "| trees | %d |" % report["world"]["trees"],
             "| finished | %s |" % m["finished"],
             "| collisions | %d |" % m["collisions"],
             "| skipped waypoints | %d |" % m["skipped_waypoints"],
             "| flight time (sim) | %.1f s |" % m["flight_time_s"],
             "| wall time | %.1f s |" % m["wall_time_s"],
             "| scouting path | %.1f m |" % m["path_length_m"]["scouting"],
             "| camera frames received | %d |" % report["camera"]["depth_frames"],
             ""]
    if m.get("stopped_at"):
        lines += ["Stopped early: %s" % m["stopped_at"], ""]
    lines += ["![top view](top_view.png)", ""]
    atomic_write_text(os.path.join(output, "report.md"), "\n".join(lines))
