"""Darknet .cfg files: parsing and validation (ROS-free).

A Darknet cfg is a list of ``[section]`` blocks of ``key=value`` lines; the first block is
``[net]`` (input size and Darknet's own training keys), every later block is one layer, numbered
from 0. orchard_yolo builds YOLOv3 and YOLOv3-tiny (the paper's section 7) from the two cfg files
in ``cfg/`` and supports the layer types they use: convolutional, shortcut, route, upsample,
maxpool, yolo. ``parse_cfg`` returns typed blocks and refuses anything else with a message that
names the line and the layer.
"""
import os
from dataclasses import dataclass, field

PACKAGE_DIR = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
CFG_DIR = os.path.join(PACKAGE_DIR, "cfg")
MODEL_NAMES = ("yolov3-tiny", "yolov3")

LAYER_KEYS = {
    "convolutional": {"batch_normalize", "filters", "size", "stride", "pad", "padding", "activation"},
    "shortcut": {"from", "activation"},
    "route": {"layers"},
    "upsample": {"stride"},
    "maxpool": {"size", "stride"},
    "yolo": {"mask", "anchors", "classes", "num", "jitter", "ignore_thresh", "truth_thresh", "random"},
}
ACTIVATIONS = ("leaky", "linear")


class CfgError(ValueError):
    """A cfg file that orchard_yolo cannot build; the message names the line / layer."""


@dataclass
class Block:
    """One cfg section: its type, its raw key/values and the line it starts on."""
    type: str
    options: dict = field(default_factory=dict)
    line: int = 0
    index: int = -1          # layer number (-1 for [net])

    def where(self):
        return "layer %d [%s] (line %d)" % (self.index, self.type, self.line)

    def get_int(self, key, default=None):
        if key not in self.options:
            if default is None:
                raise CfgError("%s: missing key '%s'" % (self.where(), key))
            return default
        try:
            return int(self.options[key])
        except ValueError:
            raise CfgError("%s: %s=%r is not an integer" % (self.where(), key, self.options[key]))

    def get_float(self, key, default=None):
        if key not in self.options:
            if default is None:
                raise CfgError("%s: missing key '%s'" % (self.where(), key))
            return default
        try:
            return float(self.options[key])
        except ValueError:
            raise CfgError("%s: %s=%r is not a number" % (self.where(), key, self.options[key]))

    def get_ints(self, key):
        if key not in self.options:
            raise CfgError("%s: missing key '%s'" % (self.where(), key))
        try:
            return [int(v) for v in self.options[key].split(",") if v.strip()]
        except ValueError:
            raise CfgError("%s: %s=%r is not a list of integers" % (self.where(), key, self.options[key]))


@dataclass
class NetConfig:
    """The [net] block: input geometry (training keys are kept raw in ``options``)."""
    width: int = 416
    height: int = 416
    channels: int = 3
    options: dict = field(default_factory=dict)


def resolve_cfg(name_or_path):
    """Path of a cfg: a model name ("yolov3-tiny", "yolov3") or a file path."""
    if name_or_path in MODEL_NAMES:
        return os.path.join(CFG_DIR, name_or_path + ".cfg")
    if not os.path.exists(name_or_path):
        raise CfgError("cfg %r: no such file (model names: %s)" % (name_or_path, ", ".join(MODEL_NAMES)))
    return name_or_path


def default_weights(model):
    """The shipped weights of a model name (weights/<model>_orchard.pt), '' if there are none."""
    path = os.path.join(PACKAGE_DIR, "weights", "%s_orchard.pt" % model)
    return path if os.path.exists(path) else ""


def read_cfg_text(name_or_path):
    path = resolve_cfg(name_or_path)
    try:
        with open(path, encoding="utf-8") as f:
            return f.read()
    except UnicodeDecodeError as exc:
        raise CfgError("%s: not a text cfg file (byte %d is not UTF-8)" % (path, exc.start)) from None


def parse_cfg_text(text):
    """(NetConfig, [Block]) of a cfg given as text; validates every layer."""
    blocks = []
    current = None
    for lineno, raw in enumerate(text.splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        if line.startswith("["):
            if not line.endswith("]"):
                raise CfgError("line %d: unterminated section header %r" % (lineno, raw.strip()))
            current = Block(type=line[1:-1].strip().lower(), line=lineno)
            blocks.append(current)
            continue
        if current is None:
            raise CfgError("line %d: %r before the first [section]" % (lineno, raw.strip()))
        if "=" not in line:
            raise CfgError("line %d: expected key=value, got %r" % (lineno, raw.strip()))
        key, value = (s.strip() for s in line.split("=", 1))
        current.options[key] = value
    if not blocks or blocks[0].type not in ("net", "network"):
        raise CfgError("the first section must be [net]")
    nb = blocks[0]
    net = NetConfig(width=nb.get_int("width", 416), height=nb.get_int("height", 416),
                    channels=nb.get_int("channels", 3), options=dict(nb.options))
    layers = blocks[1:]
    if not layers:
        raise CfgError("no layers after [net]")
    for i, b in enumerate(layers):
        b.index = i
        _validate_block(b, i)
    if not any(b.type == "yolo" for b in layers):
        raise CfgError("no [yolo] layer: not a YOLO cfg")
    return net, layers


def parse_cfg(name_or_path):
    """(NetConfig, [Block]) of a cfg file or model name; a CfgError names the file."""
    text = read_cfg_text(name_or_path)
    try:
        return parse_cfg_text(text)
    except CfgError as exc:
        raise CfgError("%s: %s" % (resolve_cfg(name_or_path), exc)) from None


def _layer_ref(b, i, ref):
    """Absolute index of a layer reference (negative = relative) that must point backwards."""
    j = i + ref if ref < 0 else ref
    if not 0 <= j < i:
        raise CfgError("%s: reference %d points to layer %d, outside 0..%d" % (b.where(), ref, j, i - 1))
    return j


def _validate_block(b, i):
    if b.type not in LAYER_KEYS:
        raise CfgError("%s: unsupported layer type (supported: %s)" % (b.where(), ", ".join(LAYER_KEYS)))
    unknown = set(b.options) - LAYER_KEYS[b.type]
    if unknown:
        raise CfgError("%s: unknown key(s) %s" % (b.where(), ", ".join(sorted(unknown))))
    if b.type == "convolutional":
        if b.get_int("filters") < 1 or b.get_int("size") < 1 or b.get_int("stride", 1) < 1:
            raise CfgError("%s: filters, size and stride must be >= 1" % b.where())
        act = b.options.get("activation", "linear")
        if act not in ACTIVATIONS:
            raise CfgError("%s: activation=%s unsupported (%s)" % (b.where(), act, ", ".join(ACTIVATIONS)))
    elif b.type == "shortcut":
        _layer_ref(b, i, b.get_int("from"))
        if b.options.get("activation", "linear") != "linear":
            raise CfgError("%s: only activation=linear is supported for shortcut" % b.where())
    elif b.type == "route":
        refs = b.get_ints("layers")
        if not refs:
            raise CfgError("%s: empty layers=" % b.where())
        for r in refs:
            _layer_ref(b, i, r)
    elif b.type == "upsample":
        if b.get_int("stride", 2) < 1:
            raise CfgError("%s: stride must be >= 1" % b.where())
    elif b.type == "maxpool":
        if b.get_int("size", 2) < 1 or b.get_int("stride", 2) < 1:
            raise CfgError("%s: size and stride must be >= 1" % b.where())
    elif b.type == "yolo":
        anchors = b.get_ints("anchors")
        if len(anchors) % 2:
            raise CfgError("%s: anchors must be w,h pairs (%d numbers)" % (b.where(), len(anchors)))
        mask = b.get_ints("mask")
        n = len(anchors) // 2
        if not mask or any(not 0 <= m < n for m in mask):
            raise CfgError("%s: mask %s must index the %d anchors" % (b.where(), mask, n))
        if b.get_int("classes") < 1:
            raise CfgError("%s: classes must be >= 1" % b.where())


def yolo_anchors(block):
    """[(w, h)] pixel anchors of a [yolo] block, masked."""
    a = block.get_ints("anchors")
    pairs = [(a[2 * k], a[2 * k + 1]) for k in range(len(a) // 2)]
    return [pairs[m] for m in block.get_ints("mask")]
