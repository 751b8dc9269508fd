"""Darknet ``.weights`` files: read, write, transfer from COCO weights (ROS-free).

Layout (Darknet's ``src/parser.c``, little-endian): a header of int32 ``major, minor, revision``,
then ``seen`` (images seen in training) as 8 bytes (uint64) when ``major * 10 + minor >= 2`` and
4 bytes (int32) otherwise; then float32 values, layer by layer in cfg order, for each
[convolutional] layer only:

* with batch norm: bn bias (beta), bn scale (gamma), running mean, running variance, conv weights;
* without: conv bias, conv weights.

PyTorch-YOLOv3's ``save_darknet_weights`` writes five int32 (``0, 0, 0, seen, 0``: 20 bytes)
although version 0.0 means a 16-byte header; the readers here tell the two forms apart by the file
size (``fit_header``): whichever header leaves exactly the values the network needs.

``write_darknet_weights`` writes version ``0, 2, 0`` with a uint64 ``seen``, the form Darknet
itself and the other readers (PyTorch-YOLOv3, AlexeyAB's darknet, OpenCV's dnn) load.
``load_darknet_weights`` refuses a file that is truncated (the layer it runs out in is named),
oversized (values left after the last layer) or made for another cfg, and tells when the sizes fit
the same network with another class count (COCO's 80): ``transfer_darknet_weights`` then loads
every layer except the head convolutions before each [yolo] layer, which is how the paper started
from the COCO-pretrained weights (section 7) with a one-class head.
"""
import struct
from dataclasses import dataclass

import numpy as np
import torch
from orchard_plumbing import atomic_io

HEADER_VERSION_WRITTEN = (0, 2, 0)


class WeightsError(ValueError):
    """A .weights file that does not fit the network; the message names the layer."""


@dataclass
class WeightsHeader:
    major: int
    minor: int
    revision: int
    seen: int
    header_bytes: int       # 20 (uint64 seen) or 16 (int32 seen)


def read_header(data):
    """WeightsHeader of the bytes of a .weights file."""
    if len(data) < 16:
        raise WeightsError("not a Darknet .weights file: %d bytes, the header alone needs 16" % len(data))
    major, minor, revision = struct.unpack_from("<3i", data, 0)
    if not (0 <= major < 1000 and 0 <= minor < 1000 and revision >= 0):
        raise WeightsError("not a Darknet .weights file: header version %d.%d.%d" % (major, minor, revision))
    if major * 10 + minor >= 2:
        if len(data) < 20:
            raise WeightsError("truncated header: version %d.%d needs 20 header bytes, file has %d"
                               % (major, minor, len(data)))
        (seen,) = struct.unpack_from("<Q", data, 12)
        return WeightsHeader(major, minor, revision, int(seen), 20)
    (seen,) = struct.unpack_from("<i", data, 12)
    return WeightsHeader(major, minor, revision, int(seen), 16)


def fit_header(header, n_bytes, n_values):
    """``header`` with the header size that leaves exactly ``n_values`` float32 values in a file of
    ``n_bytes`` (16 or 20: PyTorch-YOLOv3 writes 20 bytes for version 0.0); unchanged otherwise."""
    for size in (header.header_bytes, 36 - header.header_bytes):
        if n_bytes - size == 4 * n_values:
            return WeightsHeader(header.major, header.minor, header.revision, header.seen, size)
    return header


def conv_layers(model):
    """[(layer index, conv module, bn module or None)] of the model's convolutional layers."""
    out = []
    for i, (b, m) in enumerate(zip(model.blocks, model.module_list)):
        if b.type == "convolutional":
            out.append((i, m.conv, getattr(m, "bn", None)))
    return out


def _layer_sizes(conv, bn, filters=None):
    """(n values, tensors in file order) of one convolutional layer; filters overrides out channels."""
    f = conv.out_channels if filters is None else filters
    w = f * conv.in_channels * conv.kernel_size[0] * conv.kernel_size[1] // conv.groups
    return (4 * f if bn is not None else f) + w


def expected_values(model, head_filters=None):
    """Float32 values a .weights file of this network holds (head_filters: other head size)."""
    heads = set(model.head_conv_indices())
    return sum(_layer_sizes(c, bn, head_filters if (head_filters and i in heads) else None)
               for i, c, bn in conv_layers(model))


def _describe(i, conv, bn):
    return "layer %d (convolutional, %d filters, %dx%d, %s)" % (
        i, conv.out_channels, conv.kernel_size[0], conv.kernel_size[1], "batch norm" if bn is not None else "bias")


def _class_hint(model, n_values):
    """A hint when n_values fits this network with another class count."""
    heads = model.head_conv_indices()
    na = model.module_list[heads[0] + 1].na
    per_filter = [model.module_list[i].conv.in_channels + 1 for i in heads]  # weights + bias
    base = expected_values(model) - sum(model.module_list[i].conv.out_channels * p
                                        for i, p in zip(heads, per_filter))
    rest = n_values - base
    denom = na * sum(per_filter)
    if rest > 0 and rest % denom == 0:
        classes = rest // denom - 5
        if classes >= 1 and classes != model.num_classes:
            return ("; its size fits this network with %d classes (COCO has 80): to start from it, use "
                    "transfer_darknet_weights / train --pretrained" % classes)
    return ""


def load_darknet_weights(model, path, strict=True):
    """Load a .weights file made for exactly this cfg into ``model``; returns the WeightsHeader.

    Refuses (WeightsError, nothing changed in the model) a file that ends inside a layer
    (truncated), holds values after the last layer (oversized) or fits another cfg.
    """
    with open(path, "rb") as f:
        data = f.read()
    n_expected = expected_values(model)
    header = fit_header(read_header(data), len(data), n_expected)
    body = len(data) - header.header_bytes
    if body % 4:
        raise WeightsError("%s: %d bytes after the header is not a whole number of float32 values"
                           % (path, body))
    values = np.frombuffer(data, dtype="<f4", offset=header.header_bytes)
    hint = _class_hint(model, len(values)) if len(values) != n_expected else ""
    assigned = []
    ptr = 0
    for i, conv, bn in conv_layers(model):
        need = _layer_sizes(conv, bn)
        if ptr + need > len(values):
            raise WeightsError(
                "%s is truncated or made for another cfg: %s needs %d values from value %d, the file has "
                "%d left (%d of %d expected in all)%s"
                % (path, _describe(i, conv, bn), need, ptr, len(values) - ptr, len(values), n_expected, hint))
        tensors = ([bn.bias, bn.weight, bn.running_mean, bn.running_var] if bn is not None else [conv.bias])
        tensors.append(conv.weight)
        for t in tensors:
            n = t.numel()
            assigned.append((t, values[ptr:ptr + n]))
            ptr += n
    if strict and ptr != len(values):
        last = conv_layers(model)[-1]
        raise WeightsError("%s is oversized or made for another cfg: %d values left after the last layer, %s "
                           "(%d expected in all, the file has %d)%s"
                           % (path, len(values) - ptr, _describe(*last), n_expected, len(values), hint))
    with torch.no_grad():
        for t, v in assigned:
            t.copy_(torch.from_numpy(v.copy()).view_as(t))
    return header


def transfer_darknet_weights(model, path, source_classes=80):
    """Start from weights of the same architecture trained for ``source_classes`` (COCO: 80):
    every layer is loaded except the head convolutions before each [yolo], which keep their
    initialisation (the paper's transfer learning, section 7). Returns the WeightsHeader."""
    with open(path, "rb") as f:
        data = f.read()
    heads = set(model.head_conv_indices())
    na = model.module_list[min(heads) + 1].na
    src_filters = na * (source_classes + 5)
    n_expected = expected_values(model, head_filters=src_filters)
    header = fit_header(read_header(data), len(data), n_expected)
    values = np.frombuffer(data, dtype="<f4", offset=header.header_bytes)
    if len(values) != n_expected:
        raise WeightsError("%s: %d values, a %d-class %s needs %d" % (path, len(values), source_classes,
                                                                      model.name or "network", n_expected))
    ptr = 0
    with torch.no_grad():
        for i, conv, bn in conv_layers(model):
            if i in heads:
                ptr += _layer_sizes(conv, bn, src_filters)
                continue
            tensors = ([bn.bias, bn.weight, bn.running_mean, bn.running_var] if bn is not None else [conv.bias])
            for t in tensors + [conv.weight]:
                n = t.numel()
                t.copy_(torch.from_numpy(values[ptr:ptr + n].copy()).view_as(t))
                ptr += n
    return header


def write_darknet_weights(model, path, seen=0):
    """Write ``model`` as a Darknet .weights file (header 0.2.0 + uint64 seen), atomically."""
    parts = [struct.pack("<3iQ", *HEADER_VERSION_WRITTEN, int(seen))]
    for i, conv, bn in conv_layers(model):
        tensors = ([bn.bias, bn.weight, bn.running_mean, bn.running_var] if bn is not None else [conv.bias])
        tensors.append(conv.weight)
        for t in tensors:
            parts.append(t.detach().cpu().float().numpy().astype("<f4").tobytes())
    atomic_io.write_bytes(path, b"".join(parts))
    return path
