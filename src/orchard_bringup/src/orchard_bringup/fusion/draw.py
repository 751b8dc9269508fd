"""Example frames for the report: the colour image with the YOLO boxes (blue, score and height),
the PCP clusters as projected into it (orange; white when the fused detector rejected them) and
the fused detections (green, height), as the paper's figure 9 shows heights in the box corner."""
import math

import cv2
import numpy as np

COLOURS = dict(yolo=(40, 120, 255), pcp=(255, 150, 0), rejected=(230, 230, 230), fused=(0, 220, 60))   # RGB


def _label(img, text, x, y, colour, scale):
    (tw, th), base = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, 0.5 * scale, 1)
    y = max(th + 2, int(y))
    x = int(max(0, min(x, img.shape[1] - tw - 2)))
    cv2.rectangle(img, (x, y - th - 2), (x + tw + 2, y + base - 2), colour, -1)
    cv2.putText(img, text, (x + 1, y - 2), cv2.FONT_HERSHEY_SIMPLEX, 0.5 * scale, (0, 0, 0), 1, cv2.LINE_AA)


def _h(v):
    return "?" if v is None or not math.isfinite(v) else "%.2f m" % v


def draw_example(rgb, drawing):
    """RGB uint8 copy of the image with a fused frame's drawing (session's frame.drawing) on it."""
    img = np.ascontiguousarray(rgb, dtype=np.uint8).copy()
    scale = max(0.4, min(img.shape[:2]) / 700.0)
    t = max(1, int(round(2 * scale)))

    def rect(b, colour, thick):
        x0, y0, x1, y1 = (int(round(v)) for v in b)
        cv2.rectangle(img, (x0, y0), (x1, y1), colour, thick)
    for box, h, score in drawing.get("yolo", []):
        rect(box, COLOURS["yolo"], t)
        _label(img, "yolo %s %.2f" % (_h(h), score), box[0], box[1], COLOURS["yolo"], scale)
    for box, h, kept in drawing.get("pcp", []):
        if box is None:
            continue
        c = COLOURS["pcp"] if kept else COLOURS["rejected"]
        rect(box, c, max(1, t - 1))
        _label(img, "pcp %s" % _h(h), box[0], box[3], c, scale)
    for box, h in drawing.get("fused", []):
        rect(box, COLOURS["fused"], t + 1)
        _label(img, "fused %s" % _h(h), box[0], box[1] + 18 * scale, COLOURS["fused"], scale)
    return img


def png_bytes(rgb):
    ok, buf = cv2.imencode(".png", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    if not ok:
        raise ValueError("PNG encoding failed")
    return buf.tobytes()
