"""Command lines of frames_to_bag and bag_to_frames (realsense_bag.py does the work)."""
import argparse
import sys

from .realsense_bag import ALIGNED_TOPIC, COLOR_INFO_TOPIC, COLOR_TOPIC, FramesError, bag_to_frames, frames_to_bag


def _progress(label):
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    bar = {}

    def update(done, total):
        if "bar" not in bar:
            bar["bar"] = tqdm(total=total, desc=label, unit="frame", file=sys.stderr)
        bar["bar"].update(done - bar["bar"].n)
        if done >= total:
            bar["bar"].close()
    return update


def frames_to_bag_main(argv=None):
    p = argparse.ArgumentParser(
        prog="frames_to_bag", description="A folder of RGB + depth frames into a realsense-ros style bag "
        "(rs_aligned_depth.launch's topics: colour rgb8, depth aligned to it as 16UC1 mm, their camera_info, "
        "/tf_static), for playback.launch. FOLDER holds color/NAME.png|jpg and depth/NAME.png (16-bit) or "
        "depth/NAME.npy (float metres) with the same names.")
    p.add_argument("folder", help="frames folder (color/, depth/)")
    p.add_argument("--intrinsics", required=True, help="camera_info YAML of the colour camera (rostopic echo or "
                   "camera_calibration layout); the depth is aligned to it")
    p.add_argument("--out", required=True, help="bag to write (atomically)")
    p.add_argument("--fps", type=float, default=15.0, help="frame rate of the stamps (15)")
    p.add_argument("--start", type=float, default=0.0, help="stamp of the first frame, s (0)")
    p.add_argument("--depth-scale", type=float, default=0.001, help="m per unit of the 16-bit depth PNGs (0.001: mm)")
    args = p.parse_args(argv)
    try:
        n = frames_to_bag(args.folder, args.intrinsics, args.out, args.fps, args.start, args.depth_scale,
                          progress=_progress("frames_to_bag"))
    except (FramesError, OSError) as exc:
        print("frames_to_bag: error: %s" % exc, file=sys.stderr)
        return 2
    print("frames_to_bag: %d frames -> %s" % (n, args.out))
    return 0


def bag_to_frames_main(argv=None):
    p = argparse.ArgumentParser(
        prog="bag_to_frames", description="A bag's colour and (aligned) depth images into a frames folder: "
        "OUT/color/NNNNNN.png, OUT/depth/NNNNNN.png (16-bit mm), OUT/intrinsics.yaml, OUT/frames.csv "
        "(index, name, stamp); frames_to_bag reads it back.")
    p.add_argument("bag")
    p.add_argument("--out", required=True, help="frames folder to write")
    p.add_argument("--color-topic", default=COLOR_TOPIC)
    p.add_argument("--depth-topic", default=ALIGNED_TOPIC, help="depth aligned to the colour (%s)" % ALIGNED_TOPIC)
    p.add_argument("--info-topic", default=COLOR_INFO_TOPIC)
    p.add_argument("--max-dt", type=float, default=0.02, help="s: a colour frame's depth is the one nearest in "
                   "stamp within this (0.02)")
    args = p.parse_args(argv)
    try:
        written, skipped = bag_to_frames(args.bag, args.out, args.color_topic, args.depth_topic, args.info_topic,
                                         args.max_dt, progress=_progress("bag_to_frames"))
    except (FramesError, OSError) as exc:
        print("bag_to_frames: error: %s" % exc, file=sys.stderr)
        return 2
    print("bag_to_frames: %d frames -> %s%s" % (written, args.out, "; %d colour frames without a depth within "
                                                "%g s skipped" % (skipped, args.max_dt) if skipped else ""))
    return 0
