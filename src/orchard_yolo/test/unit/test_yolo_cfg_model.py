"""Darknet cfg parsing and the networks it builds: layer shapes, counts (paper table 1), errors."""
import pytest
import torch

from orchard_yolo.darknet_cfg import CfgError, parse_cfg, parse_cfg_text, read_cfg_text
from orchard_yolo.model import build_model, build_model_from_text, load_model


def test_tiny_cfg_layers_and_shapes():
    net, blocks = parse_cfg("yolov3-tiny")
    assert (net.width, net.height, net.channels) == (416, 416, 3)
    assert len(blocks) == 24
    assert [b.type for b in blocks].count("convolutional") == 13
    assert [b.index for b in blocks if b.type == "yolo"] == [16, 23]
    m = build_model("yolov3-tiny").train()
    heads = m(torch.zeros(1, 3, 416, 416))
    assert [tuple(h.shape) for h in heads] == [(1, 3, 13, 13, 6), (1, 3, 26, 26, 6)]
    # route -1, 8: upsampled 128 + layer 8's 256 channels
    assert m.out_channels[20] == 384
    assert m.out_channels[15] == m.out_channels[22] == 18          # (5 + 1 class) x 3 anchors
    assert m.strides[16] == 32 and m.strides[23] == 16
    m.eval()
    with torch.no_grad():
        out = m(torch.zeros(2, 3, 416, 416))
    assert tuple(out.shape) == (2, 3 * (13 * 13 + 26 * 26), 6)


def test_yolov3_cfg_layers_and_shapes():
    _, blocks = parse_cfg("yolov3")
    assert len(blocks) == 107
    assert sum(b.type == "convolutional" for b in blocks) == 75
    assert sum(b.type == "shortcut" for b in blocks) == 23
    m = build_model("yolov3").train()
    heads = m(torch.zeros(1, 3, 64, 64))            # small input: grids 2, 4, 8
    assert [tuple(h.shape) for h in heads] == [(1, 3, 2, 2, 6), (1, 3, 4, 4, 6), (1, 3, 8, 8, 6)]
    assert m.out_channels[86] == 256 + 512 and m.out_channels[98] == 128 + 256
    assert [m.strides[i] for i in m.yolo_indices] == [32, 16, 8]


def test_parameter_counts_match_paper_table1():
    tiny, full = build_model("yolov3-tiny").summary(), build_model("yolov3").summary()
    assert tiny["parameters"] == 8669876
    assert full["parameters"] == 61523734
    assert abs(tiny["parameters"] / 8.6e6 - 1) < 0.02      # paper: 8.6e6
    assert abs(full["parameters"] / 6.1e7 - 1) < 0.02      # paper: 6.1e7


def _tiny_text(**replace):
    text = read_cfg_text("yolov3-tiny")
    for old, new in replace.items():
        text = text.replace(old, new, 1)
    return text


def test_errors_name_the_layer():
    with pytest.raises(CfgError, match=r"layer 1 \[dropout\]"):
        parse_cfg_text("[net]\nwidth=32\nheight=32\n[convolutional]\nfilters=4\nsize=1\n[dropout]\n")
    with pytest.raises(CfgError, match="unknown key"):
        parse_cfg_text(_tiny_text(**{"filters=16\n": "filters=16\nfliters=3\n"}))
    with pytest.raises(CfgError, match=r"layer 20 \[route\].*points to layer 30"):
        parse_cfg_text(_tiny_text(**{"layers=-1, 8": "layers=-1, 30"}))
    with pytest.raises(CfgError, match=r"layer 16 \[yolo\].*18 needed|layer 16 \[yolo\].*filters"):
        build_model_from_text(_tiny_text(**{"filters=18": "filters=21"}))
    with pytest.raises(CfgError, match="first section must be"):
        parse_cfg_text("[convolutional]\nfilters=1\n")
    with pytest.raises(CfgError, match="no such file"):
        load_model("/nonexistent/model.cfg")


def test_maxpool_stride1_keeps_size_and_uses_edge():
    m = build_model("yolov3-tiny")
    pool = m.module_list[11]
    x = torch.tensor([[[[1.0, -2.0], [-3.0, -4.0]]]])
    y = pool(x)
    assert tuple(y.shape) == (1, 1, 2, 2)
    # max over the cells inside the image (Darknet): negative values are not lifted to 0
    assert y.flatten().tolist() == [1.0, -2.0, -3.0, -4.0]
