"""Folders of RGB + depth frames <-> realsense-ros style bags (no ROS master; rosbag's API).

A frames folder: ``color/NAME.png|.jpg`` (8-bit colour), ``depth/NAME.png`` (16-bit, depth_scale m
per unit: mm by default, 0 = no depth) or ``depth/NAME.npy`` (float metres, 0 or NaN = none) with
the same NAMEs, and an intrinsics file of the colour camera (the depth is aligned to it): a
camera_info YAML as ``rostopic echo`` writes it (width, height, distortion_model, D, K, [R, P]) or
as camera_calibration writes it (image_width, image_height, camera_matrix, distortion_model,
distortion_coefficients). frames.csv (index, name, stamp) lists them when bag_to_frames wrote them.

The bag holds what realsense-ros' rs_aligned_depth.launch records: /camera/color/image_raw (rgb8),
/camera/color/camera_info, /camera/aligned_depth_to_color/image_raw (16UC1 mm) and its camera_info,
/tf_static (camera_link -> camera_color_frame -> camera_color_optical_frame).
"""
import csv
import io
import math
import os

import numpy as np

from orchard_plumbing import atomic_io
from orchard_plumbing.images import image_msg, image_to_array, to_depth_image_mm
from orchard_plumbing.yaml_file import YamlFileError, read_yaml

COLOR_TOPIC = "/camera/color/image_raw"
COLOR_INFO_TOPIC = "/camera/color/camera_info"
ALIGNED_TOPIC = "/camera/aligned_depth_to_color/image_raw"
ALIGNED_INFO_TOPIC = "/camera/aligned_depth_to_color/camera_info"
COLOR_FRAME = "camera_color_optical_frame"
COLOR_EXTS = (".png", ".jpg", ".jpeg")
DEPTH_EXTS = (".png", ".npy")


class FramesError(ValueError):
    """A frames folder, intrinsics file or bag that cannot be converted; names the file and why."""


# --- intrinsics -----------------------------------------------------------------------------------
def _numbers(doc, key, n, path):
    value = doc.get(key)
    if isinstance(value, dict):            # camera_calibration: {rows, cols, data}
        value = value.get("data")
    try:
        out = [float(v) for v in value]
    except (TypeError, ValueError):
        raise FramesError("%s: %s must be a list of %s numbers" % (path, key, n)) from None
    if isinstance(n, int) and len(out) != n or not all(math.isfinite(v) for v in out):
        raise FramesError("%s: %s must be %s finite numbers, got %d" % (path, key, n, len(out)))
    return out


def read_intrinsics(path):
    """sensor_msgs/CameraInfo of an intrinsics YAML (either layout), checked."""
    from sensor_msgs.msg import CameraInfo
    try:
        doc = read_yaml(path)
    except YamlFileError as exc:
        raise FramesError(str(exc)) from None
    width, height = doc.get("width", doc.get("image_width")), doc.get("height", doc.get("image_height"))
    if not (isinstance(width, int) and isinstance(height, int) and width > 0 and height > 0):
        raise FramesError("%s: width and height (or image_width, image_height) must be positive integers" % path)
    k = _numbers(doc, "K" if "K" in doc else "camera_matrix", 9, path)
    if not (k[0] > 0 and k[4] > 0):
        raise FramesError("%s: the camera matrix has no positive focal length (fx %g, fy %g)" % (path, k[0], k[4]))
    d_key = "D" if "D" in doc else "distortion_coefficients"
    d = _numbers(doc, d_key, "any", path) if d_key in doc else []
    msg = CameraInfo(width=width, height=height, K=k, D=d,
                     distortion_model=str(doc.get("distortion_model") or "plumb_bob"))
    r_key = "R" if "R" in doc else "rectification_matrix"
    msg.R = _numbers(doc, r_key, 9, path) if r_key in doc else [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    p_key = "P" if "P" in doc else "projection_matrix"
    msg.P = _numbers(doc, p_key, 12, path) if p_key in doc else [k[0], 0.0, k[2], 0.0, 0.0, k[4], k[5], 0.0,
                                                                  0.0, 0.0, 1.0, 0.0]
    return msg


def intrinsics_yaml(info):
    """The rostopic-echo layout of a CameraInfo, as read_intrinsics reads it."""
    import yaml
    return yaml.safe_dump({"width": int(info.width), "height": int(info.height),
                           "distortion_model": info.distortion_model, "D": [float(v) for v in info.D],
                           "K": [float(v) for v in info.K], "R": [float(v) for v in info.R],
                           "P": [float(v) for v in info.P]}, default_flow_style=None, sort_keys=False)


# --- frames folders -------------------------------------------------------------------------------
def _by_stem(folder, exts):
    if not os.path.isdir(folder):
        raise FramesError("%s: not a folder" % folder)
    out = {}
    for name in sorted(os.listdir(folder)):
        stem, ext = os.path.splitext(name)
        if ext.lower() in exts:
            if stem in out:
                raise FramesError("%s: two files for frame %s (%s, %s)" % (folder, stem, out[stem], name))
            out[stem] = os.path.join(folder, name)
    return out


def pair_frames(folder):
    """[(name, colour path, depth path)] of a frames folder, sorted by name; every colour frame
    must have its depth and the other way round."""
    color = _by_stem(os.path.join(folder, "color"), COLOR_EXTS)
    depth = _by_stem(os.path.join(folder, "depth"), DEPTH_EXTS)
    if not color:
        raise FramesError("%s: no colour frame (%s)" % (os.path.join(folder, "color"), ", ".join(COLOR_EXTS)))
    lonely = sorted(set(color) ^ set(depth))
    if lonely:
        raise FramesError("%s: frames without their pair in color/ and depth/: %s%s" % (
            folder, ", ".join(lonely[:5]), " ..." if len(lonely) > 5 else ""))
    return [(name, color[name], depth[name]) for name in sorted(color)]


def read_color(path):
    """(H, W, 3) uint8 RGB."""
    import cv2
    img = cv2.imread(path, cv2.IMREAD_COLOR)
    if img is None:
        raise FramesError("%s: not an image OpenCV can read" % path)
    return img[:, :, ::-1].copy()


def read_depth_mm(path, depth_scale):
    """(H, W) uint16 depth in mm (0 = none) of a 16-bit PNG (depth_scale m per unit) or a float .npy (m)."""
    if path.lower().endswith(".npy"):
        try:
            m = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as exc:
            raise FramesError("%s: not a NumPy array file (%s)" % (path, exc)) from None
        if m.ndim != 2 or not np.issubdtype(m.dtype, np.floating):
            raise FramesError("%s: a depth .npy must be a 2-D float array of metres, not %s %s"
                              % (path, m.dtype, "x".join(map(str, m.shape))))
    else:
        import cv2
        raw = cv2.imread(path, cv2.IMREAD_UNCHANGED)
        if raw is None:
            raise FramesError("%s: not an image OpenCV can read" % path)
        if raw.dtype != np.uint16 or raw.ndim != 2:
            raise FramesError("%s: a depth PNG must be 16-bit single channel, not %s with %d channel(s)"
                              % (path, raw.dtype, 1 if raw.ndim == 2 else raw.shape[2]))
        if depth_scale == 0.001:
            return raw
        m = raw.astype(np.float64) * depth_scale
    return to_depth_image_mm(m)


# --- frames -> bag --------------------------------------------------------------------------------
def _static_tf(stamp):
    """rs_camera.launch's colour frames (identity mount: the colour camera is camera_link)."""
    from geometry_msgs.msg import TransformStamped
    from tf2_msgs.msg import TFMessage
    out = []
    for parent, child, q in (("camera_link", "camera_color_frame", (0.0, 0.0, 0.0, 1.0)),
                             ("camera_color_frame", COLOR_FRAME, (-0.5, 0.5, -0.5, 0.5))):
        t = TransformStamped()
        t.header.stamp, t.header.frame_id, t.child_frame_id = stamp, parent, child
        t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z, t.transform.rotation.w = q
        out.append(t)
    return TFMessage(transforms=out)


def _image(pixels, encoding, stamp, seq):
    msg = image_msg(pixels, encoding, COLOR_FRAME, stamp)
    msg.header.seq = seq
    return msg


def frames_to_bag(folder, intrinsics, out, fps=15.0, start=0.0, depth_scale=0.001, progress=None):
    """Writes the bag of a frames folder (atomically: a failure leaves no bag). Returns the frame count."""
    import rosbag
    import rospy
    if not (fps > 0 and math.isfinite(fps)):
        raise FramesError("fps must be a positive number, not %r" % fps)
    info = read_intrinsics(intrinsics)
    frames = pair_frames(folder)
    def stamp(k):   # exact in ns: from_sec(5.1) would give 5.099999999
        return rospy.Time(0, int(round(start * 1e9 + k * 1e9 / fps)))
    t0 = stamp(0)

    def write(tmp):
        with rosbag.Bag(tmp, "w") as bag:
            bag.write("/tf_static", _static_tf(t0), t0)
            for k, (name, color_path, depth_path) in enumerate(frames):
                rgb, depth = read_color(color_path), read_depth_mm(depth_path, depth_scale)
                for what, img in (("colour", rgb), ("depth", depth)):
                    if img.shape[:2] != (info.height, info.width):
                        raise FramesError("frame %s: %s is %dx%d, the intrinsics say %dx%d" % (
                            name, what, img.shape[1], img.shape[0], info.width, info.height))
                t = stamp(k)
                info.header.stamp, info.header.frame_id, info.header.seq = t, COLOR_FRAME, k
                bag.write(COLOR_TOPIC, _image(rgb, "rgb8", t, k), t)
                bag.write(COLOR_INFO_TOPIC, info, t)
                bag.write(ALIGNED_TOPIC, _image(depth, "16UC1", t, k), t)
                bag.write(ALIGNED_INFO_TOPIC, info, t)
                if progress:
                    progress(k + 1, len(frames))
    atomic_io.write_with(out, write)
    return len(frames)


# --- bag -> frames --------------------------------------------------------------------------------
def _pixels(msg):
    """(array, encoding) of a sensor_msgs/Image or CompressedImage."""
    from .playback.decompress import DecodeError, decode
    if hasattr(msg, "format"):
        try:
            return decode(msg.format, msg.data)
        except DecodeError as exc:
            raise FramesError(str(exc)) from None
    try:
        return image_to_array(msg), msg.encoding
    except ValueError as exc:
        raise FramesError(str(exc)) from None


def _bgr(pixels, encoding):
    if encoding == "rgb8":
        return pixels[:, :, ::-1]
    return pixels


def bag_to_frames(bag_path, out, color_topic=COLOR_TOPIC, depth_topic=ALIGNED_TOPIC, info_topic=COLOR_INFO_TOPIC,
                  max_dt=0.02, progress=None):
    """Writes a frames folder from a bag: each colour image with the depth image nearest in stamp
    (within max_dt s; frames without one are skipped and counted). Returns (written, skipped)."""
    import cv2
    from .playback.bag_inspection import open_bag
    from .playback.errors import PlaybackError
    try:
        bag = open_bag(bag_path)
    except PlaybackError as exc:
        raise FramesError(str(exc)) from None
    with bag:
        topics = bag.get_type_and_topic_info().topics
        for topic in (color_topic, depth_topic, info_topic):
            if topic not in topics:
                raise FramesError("%s has no %s (topics: %s)" % (bag_path, topic, ", ".join(sorted(topics))))
        depth = [(m.header.stamp.to_sec(), m) for _, m, _ in bag.read_messages(topics=[depth_topic])]
        info = next(m for _, m, _ in bag.read_messages(topics=[info_topic]))
        stamps = np.array([s for s, _ in depth])
        rows, skipped = [], 0
        os.makedirs(os.path.join(out, "color"), exist_ok=True)
        os.makedirs(os.path.join(out, "depth"), exist_ok=True)
        total = topics[color_topic].message_count
        for k, (_, msg, _) in enumerate(bag.read_messages(topics=[color_topic])):
            t = msg.header.stamp.to_sec()
            exact = "%d.%09d" % (msg.header.stamp.secs, msg.header.stamp.nsecs)
            j = int(np.argmin(np.abs(stamps - t))) if len(stamps) else -1
            if j < 0 or abs(stamps[j] - t) > max_dt:
                skipped += 1
                continue
            name = "%06d" % len(rows)
            color, enc = _pixels(msg)
            d, d_enc = _pixels(depth[j][1])
            if d_enc == "32FC1":
                d = to_depth_image_mm(d)
            atomic_io.write_with(os.path.join(out, "color", name + ".png"),
                                 lambda tmp: cv2.imwrite(tmp, _bgr(color, enc)))
            atomic_io.write_with(os.path.join(out, "depth", name + ".png"), lambda tmp: cv2.imwrite(tmp, d))
            rows.append((len(rows), name, exact))
            if progress:
                progress(k + 1, total)
    text = io.StringIO(newline="")
    writer = csv.writer(text)
    writer.writerow(["index", "name", "stamp"])
    writer.writerows(rows)
    atomic_io.write_text(os.path.join(out, "frames.csv"), text.getvalue())
    atomic_io.write_text(os.path.join(out, "intrinsics.yaml"), intrinsics_yaml(info))
    return len(rows), skipped
