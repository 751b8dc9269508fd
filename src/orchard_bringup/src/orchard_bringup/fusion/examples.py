"""The example frames of a fusion run (OUTPUT/frames/fusion_*.png): the latest colour images kept,
and a fused frame's drawing with its colour image taken at most every ``example_interval`` s."""
import collections
import math
import os

from . import perception_json
from .draw import draw_example, png_bytes

IMAGE_STAMP_TOLERANCE = 1e-3    # s: the YOLO frame's image has its stamp


class ExampleFrames:
    def __init__(self, examples_max, example_interval, image_buffer):
        self.examples_max, self.example_interval = examples_max, example_interval
        self.images = collections.deque(maxlen=max(1, image_buffer))    # (stamp, sensor_msgs/Image)
        self.examples = collections.deque(maxlen=max(0, examples_max) or 1)
        self.last_example = -math.inf

    def add_image(self, stamp, image):
        self.images.append((stamp, image))

    def consider(self, frame):
        """Keeps fused DetectionFrame ``frame`` as an example when one is due, it has something to
        draw and its YOLO frame's image is still buffered; True when kept."""
        if self.examples_max <= 0 or frame.stamp - self.last_example < self.example_interval:
            return False
        if not (frame.drawing["yolo"] or frame.drawing["pcp"]):
            return False
        img = next((m for s, m in list(self.images) if abs(s - frame.yolo_stamp) < IMAGE_STAMP_TOLERANCE), None)
        if img is None:
            return False
        from orchard_yolo.ros_conversions import image_to_rgb
        self.examples.append(dict(stamp=frame.stamp, rgb=image_to_rgb(img), drawing=frame.drawing))
        self.last_example = frame.stamp
        return True

    def kept(self):
        """The examples kept so far: dicts stamp, rgb, drawing."""
        return list(self.examples)


def write_examples(output, examples):
    """Writes ``examples`` (ExampleFrames.kept) under ``output``/frames/; their perception.json entries."""
    written = []
    for ex in examples:
        name = "frames/fusion_%010.3f.png" % ex["stamp"]
        perception_json.write_atomic(os.path.join(output, name), png_bytes(draw_example(ex["rgb"], ex["drawing"])))
        written.append(dict(file=name, stamp=ex["stamp"], methods=["pcp", "yolo", "fused"]))
    return written
