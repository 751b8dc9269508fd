"""The command line of nodes/playback and the step from options to a checked plan (ROS-free).

Options override the node's private parameters (config/playback.yaml); ``--inspect`` needs no
master and prints the bag inspection and the plan.
"""
import argparse

from .bag_inspection import inspect_bag
from .config import PlaybackConfig
from .layout import make_plan

EXIT_BAD_INPUT, EXIT_FAILED = 2, 1


def parser():
    p = argparse.ArgumentParser(
        prog="playback", description="Play a rosbag through perception (PCP + YOLO), deterministically by "
        "default; write OUTPUT/playback.json, perception.json (via /tree_fusion/save) and the report. Options "
        "override the node's private parameters (config/playback.yaml). Without a ROS master, --inspect only.")
    p.add_argument("--bag", help="bag file to play")
    p.add_argument("--output", help="folder for the results")
    p.add_argument("--layout", choices=("auto", "mission", "realsense"))
    p.add_argument("--camera", help="realsense-ros namespace (default camera)")
    p.add_argument("--use-tf", dest="use_tf", choices=("auto", "true", "false"))
    p.add_argument("--camera-pitch", dest="camera_pitch", type=float, help="deg, + = down (no tf)")
    p.add_argument("--camera-height", dest="camera_height", type=float, help="m (no tf)")
    p.add_argument("--gravity", choices=("auto", "imu", "pitch"), help="no tf: pitch and roll from the accelerometer")
    p.add_argument("--pcp-input", dest="pcp_input", choices=("auto", "cloud", "depth", "aligned"))
    p.add_argument("--mapping", choices=("auto", "true", "false"))
    p.add_argument("--step", choices=("true", "false"), help="true: deterministic stepping; false: rosbag play")
    p.add_argument("--frames", choices=("all", "answered"),
                   help="answered: give each detector only the frames its live run answered (step mode)")
    p.add_argument("--rate", type=float, help="rosbag play rate when --step false")
    p.add_argument("--inspect", action="store_true",
                   help="print the bag inspection and the playback plan, then exit (no master needed)")
    return p


def config_values(private_params, args):
    """The PlaybackConfig values: the private parameters, overridden by the options given."""
    values = dict(private_params)
    values.update({k: v for k, v in vars(args).items() if v is not None and k != "inspect"})
    if args.inspect:
        values.setdefault("output", "-")   # an inspection writes nothing
    return values


def plan_playback(values):
    """(PlaybackConfig, BagInfo, PlaybackPlan) of config values; PlaybackError when unusable."""
    cfg = PlaybackConfig.from_dict(values)
    info = inspect_bag(cfg.bag, verify=cfg.verify)
    return cfg, info, make_plan(info, cfg.plan_options())


def inspection_doc(info, plan):
    """What ``--inspect`` prints (as JSON)."""
    return dict(inspection=info.summary(), plan=plan.summary())


def plan_line(info, plan):
    """The log line that opens every playback."""
    return "bag %s: %d messages over %.1f s, %s layout; plan %s" % (
        info.path, info.message_count, info.duration, plan.layout, plan.summary())
