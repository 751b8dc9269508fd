"""Annotated detection image, as the paper's figure 9: each box with its estimated height in its
corner (ROS-free). The label reads ``2.41 m | d 2.37 m``: the paper's height (map / depth distance)
and the stem-depth height; ``?`` where a height is unknown (no camera_info, box cut by the border).
"""
import math

import cv2
import numpy as np

BOX_COLOUR = (255, 40, 40)      # RGB
TEXT_COLOUR = (255, 255, 255)


def _m(v):
    return "?" if v is None or not math.isfinite(v) else "%.2f m" % v


def annotate(rgb, det, heights, banner=None):
    """A copy of an RGB image with the N x 6 detections and their height.BoxHeight drawn on it."""
    img = np.ascontiguousarray(rgb, dtype=np.uint8).copy()
    h, w = img.shape[:2]
    scale = max(0.35, min(w, h) / 900.0)
    thick = max(1, int(round(2 * scale)))
    for k, d in enumerate(np.asarray(det).reshape(-1, 6)):
        x1, y1, x2, y2 = (int(round(v)) for v in d[:4])
        cv2.rectangle(img, (x1, y1), (x2, y2), BOX_COLOUR, thick)
        bh = heights[k] if k < len(heights) else None
        text = "%s | d %s  %.2f" % (_m(bh.height_paper), _m(bh.height_depth), d[4]) if bh is not None \
            else "%.2f" % d[4]
        (tw, th), base = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, 0.5 * scale, 1)
        ty = max(th + 2, y1)
        cv2.rectangle(img, (x1, ty - th - 2), (min(w - 1, x1 + tw + 2), ty + base - 2), BOX_COLOUR, -1)
        cv2.putText(img, text, (x1 + 1, ty - 2), cv2.FONT_HERSHEY_SIMPLEX, 0.5 * scale, TEXT_COLOUR, 1, cv2.LINE_AA)
    if banner:
        cv2.rectangle(img, (0, 0), (w - 1, int(22 * scale) + 4), (200, 0, 0), -1)
        cv2.putText(img, banner[:120], (4, int(18 * scale)), cv2.FONT_HERSHEY_SIMPLEX, 0.5 * scale, TEXT_COLOUR, 1,
                    cv2.LINE_AA)
    return img
