"""Plain records shared by the fusion modules (what the node makes of the messages)."""
import math
from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np

NAN = float("nan")


def finite(v):
    return v is not None and isinstance(v, (int, float, np.floating, np.integer)) and math.isfinite(v)


@dataclass
class Detection:
    """One orchard_msgs/TreeDetection: position in the frame of its DetectionFrame (m)."""
    method: str
    confidence: float = 1.0
    position: tuple = (NAN, NAN, NAN)
    height: float = NAN
    width: float = NAN                 # crown width (m)
    trunk_diameter: float = NAN
    distance: float = NAN
    box: tuple = (0.0, 0.0, 0.0, 0.0)  # x_min, y_min, x_max, y_max (px; zeros when not image based)
    point_count: int = 0
    tree_id: int = -1                  # as published (YOLO: the mapped tree it matched)
    height_alt: float = NAN            # YOLO: the other height estimate (stem depth), same box

    def has_box(self):
        return self.box[2] > self.box[0] and self.box[3] > self.box[1]


@dataclass
class DetectionFrame:
    """One orchard_msgs/TreeDetectionArray with the camera pose at its stamp."""
    stamp: float                       # s
    frame_id: str
    detections: List[Detection]
    processing_time: float = NAN       # s, the detector's wall time on this frame
    T_map_frame: Optional[np.ndarray] = None   # 4x4, None when tf had no answer


@dataclass
class TruthBox:
    """One orchard_msgs/TreeBox of /sim/ground_truth/frame (colour image pixels)."""
    tree_id: int
    box: tuple
    fully_in_view: bool
    in_depth_range: bool
    visible_fraction: float
    distance: float = NAN
    height: float = NAN


@dataclass
class TruthFrame:
    stamp: float
    width: int = 0                     # colour image size when known (0: unknown)
    height: int = 0
    trees: List[TruthBox] = field(default_factory=list)


@dataclass
class TruthTree:
    """One tree of /sim/ground_truth/trees (or a map tree), map frame."""
    id: int
    x: float
    y: float
    row: int = -1
    height: float = NAN
    trunk_diameter: float = NAN
    crown_width: float = NAN
    z: float = 0.0                     # ground at the stem (m, map); /sim/ground_truth/trees' position.z
