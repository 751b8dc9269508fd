"""Darknet .weights read / write (both header forms), refusals naming the layer, COCO transfer,
and checkpoints loaded with weights_only=True."""
import struct

import numpy as np
import pytest
import torch

from orchard_yolo import checkpoint as ck
from orchard_yolo import darknet_weights as dw
from orchard_yolo.darknet_cfg import read_cfg_text
from orchard_yolo.model import build_model, build_model_from_text, load_model


def _randomised(name="yolov3-tiny", seed=0):
    torch.manual_seed(seed)
    m = build_model(name)
    with torch.no_grad():
        for mod in m.modules():
            if isinstance(mod, torch.nn.BatchNorm2d):
                mod.weight.uniform_(0.5, 1.5)
                mod.bias.uniform_(-0.2, 0.2)
                mod.running_mean.uniform_(-0.3, 0.3)
                mod.running_var.uniform_(0.5, 2.0)
    return m.eval()


@pytest.fixture(scope="module")
def tiny():
    return _randomised()


def _out(m, size=96):
    torch.manual_seed(1)
    with torch.no_grad():
        return m.eval()(torch.rand(1, 3, size, size))


def test_write_read_identical_outputs(tiny, tmp_path):
    p = str(tmp_path / "t.weights")
    dw.write_darknet_weights(tiny, p, seen=123456)
    with open(p, "rb") as f:
        assert struct.unpack("<3iQ", f.read(20)) == (0, 2, 0, 123456)
    m2 = build_model("yolov3-tiny")
    h = dw.load_darknet_weights(m2, p)
    assert (h.major, h.minor, h.revision, h.seen, h.header_bytes) == (0, 2, 0, 123456, 20)
    assert torch.equal(_out(tiny), _out(m2))
    assert (tmp_path / "t.weights").stat().st_size == 20 + 4 * dw.expected_values(tiny)
    # load_model(cfg, weights) is the same path
    assert torch.equal(_out(tiny), _out(load_model("yolov3-tiny", p)))


def _with_header(model, tmp_path, header, name, drop_values=0):
    """A .weights file of ``model``'s values (less the last ``drop_values``) after ``header``."""
    p = str(tmp_path / "ours.weights")
    dw.write_darknet_weights(model, p)
    body = open(p, "rb").read()[20:]
    out = str(tmp_path / name)
    with open(out, "wb") as f:
        f.write(header + (body[:-4 * drop_values] if drop_values else body))
    return out


def test_old_header_with_int32_seen(tiny, tmp_path):
    old = _with_header(tiny, tmp_path, struct.pack("<3ii", 0, 1, 0, 777), "old.weights")  # 0.1: 4-byte seen
    m2 = build_model("yolov3-tiny")
    h = dw.load_darknet_weights(m2, old)
    assert (h.minor, h.seen, h.header_bytes) == (1, 777, 16)
    assert torch.equal(_out(tiny), _out(m2))


def test_pytorchyolo_20_byte_header_of_version_0_0(tiny, tmp_path):
    """PyTorch-YOLOv3's save_darknet_weights: np.array([0, 0, 0, seen, 0], int32), then the values."""
    header = struct.pack("<5i", 0, 0, 0, 4242, 0)
    theirs = _with_header(tiny, tmp_path, header, "pytorchyolo.weights")
    m2 = build_model("yolov3-tiny")
    h = dw.load_darknet_weights(m2, theirs)
    assert (h.major, h.minor, h.seen, h.header_bytes) == (0, 0, 4242, 20)
    assert torch.equal(_out(tiny), _out(m2))
    # two values short (one short reads as a 16-byte header): still refused
    theirs = _with_header(tiny, tmp_path, header, "short.weights", drop_values=2)
    with pytest.raises(dw.WeightsError):
        dw.load_darknet_weights(build_model("yolov3-tiny"), theirs)


def test_pytorchyolo_state_dict_loads_with_its_cfg(tiny, tmp_path):
    """torch.save(model.state_dict()) of PyTorch-YOLOv3's Darknet: layer i's modules conv_i, batch_norm_i."""
    import re
    theirs = {re.sub(r"^module_list\.(\d+)\.(conv|bn)\.",
                     lambda m: "module_list.%s.%s_%s." % (m.group(1), "conv" if m.group(2) == "conv" else "batch_norm",
                                                          m.group(1)), k): v
              for k, v in tiny.state_dict().items()}
    assert any(".batch_norm_0." in k for k in theirs)
    p = str(tmp_path / "yolov3-tiny.pth")
    torch.save(theirs, p)
    assert torch.equal(_out(tiny), _out(load_model("yolov3-tiny", p)))
    with pytest.raises(ck.CheckpointError, match="holds no cfg"):
        load_model(None, p)
    with pytest.raises(ck.CheckpointError, match="does not fit"):
        load_model("yolov3", p)


def test_truncated_file_names_the_layer(tiny, tmp_path):
    p = str(tmp_path / "t.weights")
    dw.write_darknet_weights(tiny, p)
    data = open(p, "rb").read()
    # Cut inside layer 12 (the 1024-filter convolution): the file ends before its weights.
    before = sum(dw._layer_sizes(c, bn) for i, c, bn in dw.conv_layers(tiny) if i < 12)
    cut = str(tmp_path / "cut.weights")
    with open(cut, "wb") as f:
        f.write(data[:20 + 4 * (before + 100)])
    m2 = build_model("yolov3-tiny")
    ref = m2.module_list[0].conv.weight.clone()
    with pytest.raises(dw.WeightsError, match=r"truncated.*layer 12 \(convolutional, 1024 filters"):
        dw.load_darknet_weights(m2, cut)
    assert torch.equal(ref, m2.module_list[0].conv.weight)      # nothing loaded on refusal
    with open(cut, "wb") as f:
        f.write(data[:10])
    with pytest.raises(dw.WeightsError, match="header"):
        dw.load_darknet_weights(m2, cut)


def test_oversized_and_mismatched_files_refused(tiny, tmp_path):
    p = str(tmp_path / "t.weights")
    dw.write_darknet_weights(tiny, p)
    big = str(tmp_path / "big.weights")
    with open(big, "wb") as f:
        f.write(open(p, "rb").read() + np.zeros(7, "<f4").tobytes())
    with pytest.raises(dw.WeightsError, match=r"oversized.*7 values left after the last layer, layer 22"):
        dw.load_darknet_weights(build_model("yolov3-tiny"), big)
    # A tiny file into YOLOv3: runs out in a named layer.
    with pytest.raises(dw.WeightsError, match=r"layer \d+ \(convolutional"):
        dw.load_darknet_weights(build_model("yolov3"), p)


def test_coco_80_class_file_is_detected_and_transferred(tmp_path):
    text80 = read_cfg_text("yolov3-tiny").replace("classes=1", "classes=80").replace("filters=18", "filters=255")
    coco = build_model_from_text(text80, "yolov3-tiny-coco")
    with torch.no_grad():
        for p in coco.parameters():
            p.uniform_(-0.1, 0.1)
    path = str(tmp_path / "coco.weights")
    dw.write_darknet_weights(coco, path)
    one = build_model("yolov3-tiny")
    head_before = one.module_list[15].conv.weight.clone()
    with pytest.raises(dw.WeightsError, match="fits this network with 80 classes"):
        dw.load_darknet_weights(one, path)
    dw.transfer_darknet_weights(one, path, source_classes=80)
    assert torch.equal(one.module_list[0].conv.weight, coco.module_list[0].conv.weight)
    assert torch.equal(one.module_list[21].bn.running_var, coco.module_list[21].bn.running_var)
    assert torch.equal(one.module_list[15].conv.weight, head_before)          # new one-class head
    with pytest.raises(dw.WeightsError, match="20-class"):
        dw.transfer_darknet_weights(build_model("yolov3-tiny"), path, source_classes=20)


def test_checkpoint_roundtrip_and_compact_dtypes(tiny, tmp_path):
    ref = _out(tiny)
    for dtype, tol in (("fp32", 0.0), ("fp16", 0.5), ("int8", 3.0)):
        p = str(tmp_path / ("m_%s.pt" % dtype))
        ck.save_model(p, tiny, dtype=dtype, meta=dict(note="test"))
        m = load_model(None, p)                      # cfg comes from the checkpoint
        diff = (_out(m)[..., :4] - ref[..., :4]).abs().max().item()
        assert diff <= tol, (dtype, diff)
        assert ck.load_checkpoint(p)["meta"]["note"] == "test"
    sizes = {d: (tmp_path / ("m_%s.pt" % d)).stat().st_size for d in ("fp32", "fp16", "int8")}
    assert sizes["fp16"] < 0.55 * sizes["fp32"] and sizes["int8"] < 0.3 * sizes["fp32"]


class Evil:
    def __reduce__(self):
        return (print, ("this must never run",))


def test_checkpoint_with_code_is_refused(tmp_path):
    p = str(tmp_path / "evil.pt")
    torch.save({"format": "orchard_yolo", "version": 1, "payload": Evil()}, p)
    with pytest.raises(ck.CheckpointError, match="weights_only"):
        ck.load_checkpoint(p)
    torch.save({"state_dict": {}}, str(tmp_path / "other.pt"))
    with pytest.raises(ck.CheckpointError, match="not an orchard_yolo checkpoint"):
        ck.load_checkpoint(str(tmp_path / "other.pt"))
    with open(tmp_path / "junk.pt", "wb") as f:
        f.write(b"not a zip")
    with pytest.raises(ck.CheckpointError, match="not a readable checkpoint"):
        ck.load_checkpoint(str(tmp_path / "junk.pt"))


def test_checkpoint_for_other_cfg_names_the_layer(tiny, tmp_path):
    p = str(tmp_path / "tiny.pt")
    ck.save_model(p, tiny)
    with pytest.raises(ck.CheckpointError, match="does not fit yolov3"):
        load_model("yolov3", p)
