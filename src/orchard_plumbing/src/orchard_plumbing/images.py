"""sensor_msgs/Image <-> NumPy arrays and realsense-ros' 16UC1 millimetre depth, for every package
that writes or reads images without cv_bridge's C++ (the simulator, bag tools, tests).

Encodings: rgb8, bgr8, mono8, 16UC1, mono16, 32FC1 (what realsense-ros and the simulator use);
another raises ValueError naming it. Depth in mm: 0 = no depth, as realsense-ros publishes it.
"""
import numpy as np

_DTYPES = {"rgb8": (np.uint8, 3), "bgr8": (np.uint8, 3), "mono8": (np.uint8, 1),
           "16UC1": (np.uint16, 1), "mono16": (np.uint16, 1), "32FC1": (np.float32, 1)}


def image_msg(array, encoding, frame_id, stamp):
    """sensor_msgs/Image from an (H, W) or (H, W, C) array (rgb8, 16UC1, 32FC1, ...)."""
    from sensor_msgs.msg import Image
    from std_msgs.msg import Header
    array = np.ascontiguousarray(array)
    msg = Image()
    msg.header = Header(stamp=stamp, frame_id=frame_id)
    msg.height, msg.width = array.shape[:2]
    msg.encoding = encoding
    msg.is_bigendian = 0
    msg.step = array.strides[0]
    msg.data = array.tobytes()
    return msg


def image_to_array(msg):
    """(H, W[, C]) array of an rgb8 / bgr8 / mono8 / 16UC1 / mono16 / 32FC1 image message;
    ValueError names an unsupported encoding or data that does not fill the image."""
    if msg.encoding not in _DTYPES:
        raise ValueError("unsupported image encoding '%s' (supported: %s)" % (msg.encoding, ", ".join(_DTYPES)))
    dtype, channels = _DTYPES[msg.encoding]
    itemsize = np.dtype(dtype).itemsize
    if msg.step < msg.width * channels * itemsize or len(msg.data) < msg.step * msg.height:
        raise ValueError("image data size %d does not match %dx%d step %d"
                         % (len(msg.data), msg.width, msg.height, msg.step))
    rows = np.frombuffer(msg.data, dtype=np.uint8, count=msg.step * msg.height).reshape(msg.height, msg.step)
    flat = rows[:, :msg.width * channels * itemsize].copy().view(dtype)
    return flat.reshape(msg.height, msg.width, channels) if channels > 1 else flat.reshape(msg.height, msg.width)


def to_depth_image_mm(z):
    """uint16 depth image in mm (realsense-ros 16UC1) of depth in m, 0 where invalid (0, NaN, inf),
    65535 (65.535 m) at most."""
    z = np.asarray(z, dtype=np.float32)
    ok = np.isfinite(z) & (z > 0)
    mm = np.rint(np.where(ok, z, 0.0) * 1000.0)
    return np.clip(mm, 0, 65535).astype(np.uint16)
