"""sensor_msgs/CompressedImage payloads -> pixel arrays, as image_transport's compressed and
compressedDepth plugins write them (realsense-ros bags record .../compressed and .../compressedDepth).

* compressed: a JPEG or PNG file; colour comes back as bgr8 (OpenCV's order), grey as mono8;
* compressedDepth: a 12-byte header (int32 format, float32 depthQuantA, depthQuantB) then a PNG.
  16UC1 depth is the PNG as is (mm); 32FC1 depth was stored as inverse depth,
  depth = depthQuantA / (value - depthQuantB), value 0 = invalid.
"""
import struct

import numpy as np

DEPTH_HEADER = struct.Struct("<iff")


class DecodeError(ValueError):
    """A payload that cannot be decoded; the message says why."""


def decode(fmt, data):
    """(array, encoding) of a CompressedImage with ``format`` fmt and bytes ``data``."""
    import cv2
    buf = np.frombuffer(bytes(data), np.uint8)
    if "compressedDepth" in fmt:
        if buf.size <= DEPTH_HEADER.size:
            raise DecodeError("compressedDepth payload of %d bytes is shorter than its header" % buf.size)
        _, quant_a, quant_b = DEPTH_HEADER.unpack_from(bytes(data[:DEPTH_HEADER.size]))
        img = cv2.imdecode(buf[DEPTH_HEADER.size:], cv2.IMREAD_UNCHANGED)
        if img is None:
            raise DecodeError("compressedDepth payload is not a PNG")
        if fmt.split(";")[0].strip() == "32FC1":
            inv = img.astype(np.float32)
            depth = np.zeros_like(inv)
            valid = inv > 0
            depth[valid] = quant_a / (inv[valid] - quant_b)
            return depth, "32FC1"
        if img.dtype != np.uint16:
            raise DecodeError("compressedDepth PNG is %s, expected 16-bit" % img.dtype)
        return img, "16UC1"
    img = cv2.imdecode(buf, cv2.IMREAD_UNCHANGED)
    if img is None:
        raise DecodeError("compressed payload (format %r) is not a JPEG or PNG" % fmt)
    if img.ndim == 2:
        return img, ("mono8" if img.dtype == np.uint8 else "mono16")
    if img.shape[2] == 4:
        return np.ascontiguousarray(img[..., :3]), "bgr8"
    return img, "bgr8"


def image_msg(image_class, header, pixels, encoding):
    """A sensor_msgs/Image (``image_class``) of decoded ``pixels`` with the compressed one's header."""
    m = image_class(header=header, height=pixels.shape[0], width=pixels.shape[1], encoding=encoding, is_bigendian=0)
    m.step = int(pixels.strides[0])
    m.data = pixels.tobytes()
    return m
