"""The detection methods the report knows, in the paper's table order, and how to print them."""

# Box detectors evaluated at three IoU thresholds (Table 1's upper rows); the others are cluster based.
BOX_METHODS = ("yolov3", "yolov3-tiny")
CLUSTER_METHODS = ("pcp", "fused")
METHODS = BOX_METHODS + CLUSTER_METHODS

LABELS = {
    "yolov3": "YOLOv3",
    "yolov3-tiny": "YOLOv3-tiny",
    "pcp": "Point Cloud Processing",
    "fused": "Fused (YOLO-gated PCP)",
}


def _split(method):
    """"yolov3-tiny/depth" -> ("yolov3-tiny", "depth"): tree_fusion's alternative YOLO height."""
    base, _, variant = method.partition("/")
    return base, variant


def label(method):
    base, variant = _split(method)
    text = LABELS.get(base, base)
    return "%s (%s height)" % (text, variant) if variant else text


def ordered(names):
    """Known methods in table order, each followed by its variants, then any others (sorted), so
    that a new method still shows."""
    def key(name):
        base, variant = _split(name)
        return (METHODS.index(base) if base in METHODS else len(METHODS), base, variant)
    return sorted(set(names), key=key)
