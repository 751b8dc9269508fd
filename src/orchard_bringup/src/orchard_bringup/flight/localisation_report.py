"""The localisation report of a scouting flight: the trees found against the simulator's ground
truth, localisation.json, trees.csv and top_view.png. The world args it records are read under
~world_param_ns (none on a real flight)."""
import math
import os

import numpy as np
import rosgraph.names
import rospy
from orchard_msgs.msg import TreeArray

from orchard_mapping import evaluation
from orchard_mapping.evaluation import TreeXY
from orchard_plumbing import messages

from . import names
from .mapping_client import ground_z_max
from .topics import Latest

# The world args the simulator sets under its world namespace (orchard_sim config/world.yaml).
WORLD_KEYS = ("rows", "trees_per_row", "row_spacing", "tree_spacing", "row_angle", "missing", "height_min",
              "height_max", "seed", "season", "day")


def trees_of(msg):
    """The trees of an orchard_msgs/TreeArray as the evaluation takes them."""
    return [TreeXY(id=t.id, x=t.x, y=t.y, row=t.row, height=t.height, crown_width=t.crown_width)
            for t in messages.trees_from_msg(msg)]


def truth_trees(timeout=120.0, latest=None):
    """The simulator's latched true trees (orchard_msgs/TreeArray); RuntimeError when none came."""
    latest = latest or Latest(names.GROUND_TRUTH_TREES, TreeArray)
    msg = latest.wait(timeout)
    if msg is None:
        raise RuntimeError("no %s" % rospy.resolve_name(names.GROUND_TRUTH_TREES))
    return msg


def world_params(param_ns):
    """The world args under param_ns (the simulator's /orchard_sim/world): each None where absent,
    all None for param_ns '' (a real flight has no simulated world)."""
    if not param_ns:
        return {k: None for k in WORLD_KEYS}
    return {k: rospy.get_param(rosgraph.names.ns_join(param_ns, k), None) for k in WORLD_KEYS}


def row_direction(trees):
    """Row direction (rad) from the rows the localisation gave (first row with 2+ trees)."""
    rows = {}
    for t in trees:
        rows.setdefault(t.row, []).append(t)
    best = None
    for members in rows.values():
        if len(members) >= 2:
            xy = np.array([[t.x, t.y] for t in members])
            xy -= xy.mean(axis=0)
            w, v = np.linalg.eigh(xy.T @ xy)
            d = v[:, -1]
            a = math.atan2(d[1], d[0])
            a = (a + math.pi / 2) % math.pi - math.pi / 2
            if best is None or len(members) > best[0]:
                best = (len(members), a)
    return None if best is None else best[1]


def finite(value):
    """JSON has no NaN: non-finite floats become None, recursively."""
    if isinstance(value, dict):
        return {k: finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def fmt(v):
    return "n/a" if v is None else "%.3f" % v


def write_localisation_outputs(output, report, estimates, truths, final, plot_args=None, name="[flight]"):
    """localisation.json (report), trees.csv and, with plot_args (top_view_png's keyword
    arguments without path and title), top_view.png."""
    evaluation.write_json(os.path.join(output, "localisation.json"), finite(report))
    evaluation.write_trees_csv(os.path.join(output, "trees.csv"), estimates, truths, final)
    if plot_args is not None:
        from orchard_mapping.plot import top_view_png
        try:
            top_view_png(os.path.join(output, "top_view.png"), ground_z_max=ground_z_max(),
                         title="scout and map: %d found, %d missed, %d spurious, max deviation %s m, mean %s m, rows %s"
                               % (final.found, final.missed, final.spurious, fmt(final.max_deviation_m),
                                  fmt(final.mean_deviation_m), "right" if final.rows_correct else "wrong"),
                         **plot_args)
        except Exception as exc:  # a plot must not lose the figures
            rospy.logerr("%s top view not written: %s", name, exc)


def localisation_report(sp, out, flight, truths, estimates, final, direction, map_file, map_saved, voxels,
                        flight_time, wall_time, world):
    """The localisation.json content (the report's `localisation` keys first, then the extras);
    world: world_params() of the flight."""
    report = final.to_dict()
    report.update({
        "meets_paper": evaluation.meets_paper(final),
        "centre_method": "auto",
        "row_direction_deg": math.degrees(direction) if direction is not None else None,
        "stages": out.stages,
        "world": dict(world),
        "mission": {
            "scouting_waypoints": len(out.scouting_poses), "step_length_m": out.plan.step_length,
            "altitude_m": out.altitude, "fov_horizontal_deg": out.fov,
            "path_length_m": {"scouting": out.plan.path_length, "lane_pass": out.lane_planned},
            "flown_m": flight.flown, "flown_scouting_m": out.scouting_flown,
            "flight_time_s": flight_time, "scouting_time_s": out.scouting_time, "lane_pass_time_s": out.lane_time,
            "wall_time_s": wall_time,
            "real_time_factor": flight_time / wall_time if wall_time > 0 else None,
            "failed_goals": list(flight.failed_goals), "collisions": flight.collisions,
        },
        "map": {"file": map_file if map_saved else None, "occupied_voxels": int(len(voxels))},
        "collection_waypoints": len(out.loc.collection_waypoints.poses),
        "lane_waypoints": len(out.lane_poses),
    })
    report["truth"] = {"trees": len(truths)}
    return report


def scout_plot_args(voxels, estimates, truths, direction, out, lane_pass):
    from orchard_mapping.plot import row_lines_from
    return dict(voxels=voxels, estimates=estimates, truths=truths,
                row_lines=row_lines_from(estimates, direction) if direction is not None else [],
                scouting=[(p.position.x, p.position.y) for p in out.scouting_poses],
                collection=[(p.position.x, p.position.y, messages.yaw_of(p.orientation))
                            for p in out.loc.collection_waypoints.poses],
                lane=[(p.position.x, p.position.y) for p in out.lane_poses] if lane_pass else [])
