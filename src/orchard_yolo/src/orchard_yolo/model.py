"""YOLOv3 / YOLOv3-tiny as a PyTorch module built from a Darknet cfg (the paper's section 7; ROS-free).

``Darknet(net, blocks)`` builds the layers of a parsed cfg (darknet_cfg.parse_cfg) in order; its
state_dict names follow the layer numbers (``module_list.12.conv.weight``), so the Darknet
``.weights`` order is the module order (darknet_weights). ``forward`` returns, in training mode,
one raw ``(B, A, G_y, G_x, 5 + C)`` tensor per [yolo] layer (for the loss), and in eval mode the
decoded ``(B, N, 5 + C)`` predictions ``cx, cy, w, h`` (input pixels), objectness and class scores
(sigmoids), as Darknet's and PyTorch-YOLOv3's inference does.

``load_model(cfg, weights=None)`` is the one entry point (STYLE.md point 10): cfg is a model name
(``yolov3-tiny``, ``yolov3``) or a cfg path, weights a Darknet ``.weights`` file, an orchard_yolo
checkpoint ``.pt`` (which may carry its own cfg, then cfg may be None) or None (random init).
"""
import math

import torch
import torch.nn as nn
import torch.nn.functional as F

from .darknet_cfg import CfgError, parse_cfg, parse_cfg_text, read_cfg_text, yolo_anchors

LEAKY_SLOPE = 0.1      # Darknet's leaky ReLU
BN_EPS = 1e-5          # Darknet's batch-norm epsilon (.000001 in the source; PyTorch-YOLOv3 uses 1e-5)
BN_MOMENTUM = 0.1      # PyTorch convention (= Darknet's .99 running average with 1 - 0.99 ~ 0.01; 0.1 for short runs)


MAXPOOL_PADDINGS = ("darknet", "zeros")


class MaxPoolDarknet(nn.Module):
    """Darknet's maxpool: a stride-1 pool keeps the size, padding right/bottom (max over valid cells).

    ``padding = "zeros"`` pads with zeros instead, as PyTorch-YOLOv3 does (``nn.ZeroPad2d((0, 1,
    0, 1))``): in the last row and column a negative activation then reads 0 (yolov3-tiny's
    logits up to 0.185 apart there); set it for a model trained with PyTorch-YOLOv3."""

    def __init__(self, size, stride, padding="darknet"):
        super().__init__()
        self.size, self.stride, self.padding = size, stride, padding

    def forward(self, x):
        if self.stride == 1 and self.size > 1:
            pad = (0, self.size - 1, 0, self.size - 1)
            # Darknet takes the max over the cells inside the image: replicating the edge is the same.
            x = F.pad(x, pad, mode="replicate") if self.padding == "darknet" else F.pad(x, pad, value=0.0)
        return F.max_pool2d(x, self.size, self.stride)


def set_maxpool_padding(model, padding):
    """Every stride-1 maxpool of ``model`` pads as ``padding`` (darknet | zeros); returns the model."""
    if padding not in MAXPOOL_PADDINGS:
        raise ValueError("maxpool padding %r: one of %s" % (padding, ", ".join(MAXPOOL_PADDINGS)))
    for m in model.modules():
        if isinstance(m, MaxPoolDarknet):
            m.padding = padding
    return model


class Upsample(nn.Module):
    def __init__(self, stride):
        super().__init__()
        self.stride = stride

    def forward(self, x):
        return F.interpolate(x, scale_factor=float(self.stride), mode="nearest")


class YoloLayer(nn.Module):
    """One detection scale: reshapes the head output, and in decode mode turns it into boxes."""

    def __init__(self, anchors, num_classes):
        super().__init__()
        self.register_buffer("anchors", torch.tensor(anchors, dtype=torch.float32), persistent=False)
        self.na = len(anchors)
        self.nc = num_classes
        self.no = num_classes + 5

    def forward(self, x, img_hw, decode):
        b, _, gy, gx = x.shape
        x = x.view(b, self.na, self.no, gy, gx).permute(0, 1, 3, 4, 2).contiguous()
        if not decode:
            return x
        stride_y, stride_x = img_hw[0] / gy, img_hw[1] / gx
        yv, xv = torch.meshgrid(torch.arange(gy, dtype=x.dtype, device=x.device),
                                torch.arange(gx, dtype=x.dtype, device=x.device), indexing="ij")
        grid = torch.stack((xv, yv), 2).view(1, 1, gy, gx, 2)
        scale = torch.tensor([stride_x, stride_y], dtype=x.dtype, device=x.device)
        xy = (x[..., 0:2].sigmoid() + grid) * scale
        wh = torch.exp(x[..., 2:4]) * self.anchors.to(x.dtype).view(1, self.na, 1, 1, 2)
        rest = x[..., 4:].sigmoid()
        return torch.cat((xy, wh, rest), -1).view(b, -1, self.no)


def _conv_block(b, in_ch):
    bn = b.get_int("batch_normalize", 0) != 0
    filters, size, stride = b.get_int("filters"), b.get_int("size"), b.get_int("stride", 1)
    pad = (size - 1) // 2 if b.get_int("pad", 0) else b.get_int("padding", 0)
    m = nn.Sequential()
    m.add_module("conv", nn.Conv2d(in_ch, filters, size, stride, pad, bias=not bn))
    if bn:
        m.add_module("bn", nn.BatchNorm2d(filters, eps=BN_EPS, momentum=BN_MOMENTUM))
    if b.options.get("activation", "linear") == "leaky":
        m.add_module("act", nn.LeakyReLU(LEAKY_SLOPE))
    return m, filters


class Darknet(nn.Module):
    """A network of Darknet layers (convolutional, shortcut, route, upsample, maxpool, yolo)."""

    def __init__(self, net, blocks, cfg_text=None, name=None):
        super().__init__()
        self.net, self.blocks = net, blocks
        self.cfg_text = cfg_text
        self.name = name
        self.module_list = nn.ModuleList()
        self.refs = {}
        self.yolo_indices = []
        out_ch = []
        in_ch = net.channels
        for i, b in enumerate(blocks):
            if b.type == "convolutional":
                m, ch = _conv_block(b, in_ch)
            elif b.type == "maxpool":
                m, ch = MaxPoolDarknet(b.get_int("size", 2), b.get_int("stride", 2)), in_ch
            elif b.type == "upsample":
                m, ch = Upsample(b.get_int("stride", 2)), in_ch
            elif b.type == "route":
                refs = [r + i if r < 0 else r for r in b.get_ints("layers")]
                self.refs[i] = refs
                m, ch = nn.Identity(), sum(out_ch[j] for j in refs)
            elif b.type == "shortcut":
                j = b.get_int("from")
                j = j + i if j < 0 else j
                if out_ch[j] != out_ch[i - 1]:
                    raise CfgError("%s: adds layer %d (%d channels) to layer %d (%d channels)"
                                   % (b.where(), j, out_ch[j], i - 1, out_ch[i - 1]))
                self.refs[i] = [j]
                m, ch = nn.Identity(), in_ch
            elif b.type == "yolo":
                anchors = yolo_anchors(b)
                nc = b.get_int("classes")
                if in_ch != len(anchors) * (nc + 5):
                    raise CfgError("%s: the layer before has %d filters, %d anchors x (5 + %d classes) = %d needed"
                                   % (b.where(), in_ch, len(anchors), nc, len(anchors) * (nc + 5)))
                m, ch = YoloLayer(anchors, nc), in_ch
                self.yolo_indices.append(i)
            else:  # parse_cfg refuses other types
                raise CfgError("%s: unsupported" % b.where())
            self.module_list.append(m)
            out_ch.append(ch)
            in_ch = ch
        self.out_channels = out_ch
        self.strides = self._layer_strides()
        self.num_classes = self.module_list[self.yolo_indices[0]].nc
        self.max_stride = max(self.strides)
        self._init_head_biases()

    # -- construction helpers -----------------------------------------------------------------
    def _layer_strides(self):
        """Output stride (input pixels per cell) of every layer."""
        strides = []
        for i, b in enumerate(self.blocks):
            prev = strides[-1] if strides else 1
            if b.type in ("convolutional", "maxpool"):
                s = prev * b.get_int("stride", 1 if b.type == "convolutional" else 2)
            elif b.type == "upsample":
                s = max(1, prev // b.get_int("stride", 2))
            elif b.type == "route":
                s = strides[self.refs[i][0]]
            else:
                s = prev
            strides.append(s)
        return strides

    def head_conv_indices(self):
        """Index of the convolution that feeds each [yolo] layer."""
        return [i - 1 for i in self.yolo_indices]

    def _init_head_biases(self):
        """Objectness prior of a from-scratch model: about 8 objects per 416x416 image (as YOLOv5's
        initialisation); weights loaded afterwards replace it."""
        for i in self.head_conv_indices():
            conv = self.module_list[i].conv
            yolo = self.module_list[i + 1]
            stride = self.strides[i]
            with torch.no_grad():
                bias = conv.bias.view(yolo.na, yolo.no)
                bias[:, 4] = math.log(8.0 / (416.0 / stride) ** 2)
                bias[:, 5:] = math.log(0.6 / max(yolo.nc - 0.99, 0.01))

    # -- inference ----------------------------------------------------------------------------
    def forward(self, x, decode=None):
        decode = (not self.training) if decode is None else decode
        img_hw = (x.shape[2], x.shape[3])
        outputs, heads = [], []
        for i, (b, m) in enumerate(zip(self.blocks, self.module_list)):
            if b.type == "route":
                refs = self.refs[i]
                x = outputs[refs[0]] if len(refs) == 1 else torch.cat([outputs[j] for j in refs], 1)
            elif b.type == "shortcut":
                x = outputs[-1] + outputs[self.refs[i][0]]
            elif b.type == "yolo":
                x = m(x, img_hw, decode)
                heads.append(x)
            else:
                x = m(x)
            outputs.append(x)
        return torch.cat(heads, 1) if decode else heads

    # -- facts for the paper's table 1 ------------------------------------------------------------
    def summary(self):
        """Layer and parameter counts (the paper's table 1 reports 53 / 6.1e7 for YOLOv3 and
        23 / 8.6e6 for YOLOv3-tiny)."""
        return dict(name=self.name, layers=len(self.blocks),
                    conv_layers=sum(b.type == "convolutional" for b in self.blocks),
                    yolo_layers=len(self.yolo_indices),
                    parameters=int(sum(p.numel() for p in self.parameters())),
                    input_size=[self.net.height, self.net.width], classes=self.num_classes)


def build_model(cfg):
    """Darknet module of a cfg name / path (random initialisation)."""
    text = read_cfg_text(cfg)
    net, blocks = parse_cfg_text(text)
    return Darknet(net, blocks, cfg_text=text, name=_model_name(cfg))


def build_model_from_text(text, name=None):
    net, blocks = parse_cfg_text(text)
    return Darknet(net, blocks, cfg_text=text, name=name)


def _model_name(cfg):
    import os
    base = os.path.basename(str(cfg))
    return base[:-4] if base.endswith(".cfg") else base


def load_model(cfg=None, weights=None, device="cpu", maxpool_padding="darknet"):
    """The detector: a Darknet module in eval mode.

    cfg: model name or cfg path; None takes the cfg stored in an orchard_yolo checkpoint.
    weights: None (random), a Darknet ``.weights`` file, or an orchard_yolo ``.pt`` checkpoint
    (loaded with ``torch.load(weights_only=True)``). maxpool_padding: darknet | zeros (a model
    trained with PyTorch-YOLOv3). Raises ValueError subclasses with a message.
    """
    if maxpool_padding not in MAXPOOL_PADDINGS:
        raise ValueError("maxpool padding %r: one of %s" % (maxpool_padding, ", ".join(MAXPOOL_PADDINGS)))
    from . import checkpoint, darknet_weights
    if weights is not None and str(weights).endswith(".weights"):
        if cfg is None:
            raise CfgError("a Darknet .weights file needs a cfg (model name or path)")
        model = build_model(cfg)
        darknet_weights.load_darknet_weights(model, weights)
    elif weights is not None:
        model = checkpoint.load_checkpoint_model(weights, cfg)
    else:
        if cfg is None:
            raise CfgError("load_model: give a cfg, a weights file, or both")
        model = build_model(cfg)
    return set_maxpool_padding(model, maxpool_padding).to(device).eval()


# re-exported for convenience
__all__ = ["Darknet", "YoloLayer", "build_model", "build_model_from_text", "load_model", "parse_cfg"]
