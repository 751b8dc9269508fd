"""Every file orchard_yolo reads, generated bad a few hundred ways (empty, truncated at every
section, random bytes, corrupted numbers and counts): each is refused with the reader's own
error, naming the file where it has one, and never with another exception or a crash."""
import os
import random
import struct
import zipfile

import numpy as np
import pytest
import torch

from orchard_yolo import checkpoint as ck
from orchard_yolo import darknet_weights as dw
from orchard_yolo import data
from orchard_yolo.darknet_cfg import CfgError, parse_cfg, read_cfg_text
from orchard_yolo.model import build_model


def _cuts(n, count):
    """About `count` cut points over [0, n), the first bytes of each section included."""
    return sorted(set([0, 1, 2, 3, 4, 8, 12, 16, 20, 24] + [n * k // count for k in range(count)]) - {n})


@pytest.fixture(scope="module")
def tiny():
    torch.manual_seed(0)
    return build_model("yolov3-tiny").eval()


def test_cfg_files(tmp_path):
    text = read_cfg_text("yolov3-tiny")
    lines = text.splitlines(keepends=True)
    rng = random.Random(3)
    variants = [text[:cut] for cut in _cuts(len(text), 120)]
    variants += ["".join(l for i, l in enumerate(lines) if i != drop) for drop in range(0, len(lines), 3)]
    for _ in range(60):  # a value replaced by a bad one
        i = rng.randrange(len(lines))
        if "=" in lines[i]:
            key = lines[i].split("=")[0]
            bad = rng.choice(["abc", "-1", "0", "1e30", "", "99999999999", "nan", "1,,2"])
            variants.append("".join(lines[:i] + ["%s=%s\n" % (key, bad)] + lines[i + 1:]))
    variants += [bytes(rng.randrange(256) for _ in range(rng.randrange(1, 400))).decode("latin-1")
                 for _ in range(30)]
    path = tmp_path / "fuzz.cfg"
    refused = 0
    for v in variants:
        path.write_text(v, encoding="latin-1")
        try:
            parse_cfg(str(path))
        except CfgError as exc:
            refused += 1
            assert "fuzz.cfg" in str(exc)
    assert len(variants) > 250
    assert refused > len(variants) // 2  # most are bad; a cut after a complete block can be a valid cfg


def test_darknet_weights_files(tiny, tmp_path):
    good = tmp_path / "good.weights"
    dw.write_darknet_weights(tiny, str(good))
    blob = good.read_bytes()
    rng = random.Random(4)
    variants = [blob[:cut] for cut in _cuts(len(blob), 150)]
    variants += [blob + bytes(k) for k in (1, 3, 4, 400)]  # oversized, odd sizes
    # Headers of no known version (a 16- or 20-byte header that fits the body is read either way).
    for major, minor, revision in ((2**31 - 1, 7, 0), (-1, 0, 0), (0, 2, -5), (0, 1000, 0)):
        variants.append(struct.pack("<iii", major, minor, revision) + blob[12:])
    variants += [bytes(rng.randrange(256) for _ in range(rng.randrange(0, 600))) for _ in range(60)]
    path = tmp_path / "fuzz.weights"
    before = {k: v.clone() for k, v in tiny.state_dict().items()}
    for v in variants:
        path.write_bytes(v)
        with pytest.raises(dw.WeightsError):
            dw.load_darknet_weights(tiny, str(path))
    # A refused file changes nothing in the model.
    for k, v in tiny.state_dict().items():
        assert torch.equal(v, before[k]), k


def test_checkpoint_files(tiny, tmp_path):
    good = tmp_path / "good.pt"
    ck.save_model(str(good), tiny, dtype="fp16")
    blob = good.read_bytes()
    rng = random.Random(5)
    variants = [blob[:cut] for cut in _cuts(len(blob), 100)]
    variants += [bytes(rng.randrange(256) for _ in range(rng.randrange(0, 2000))) for _ in range(40)]
    for member, payload in (("archive/data.pkl", b"garbage"), ("archive/version", b"3\n"), ("x", b"")):
        zpath = tmp_path / "z.pt"
        with zipfile.ZipFile(str(zpath), "w") as z:
            z.writestr(member, payload)
        variants.append(zpath.read_bytes())
    flipped = bytearray(blob)
    for i in rng.sample(range(len(flipped)), 40):  # corrupted bytes inside a valid archive
        flipped[i] ^= 0xFF
    variants.append(bytes(flipped))
    path = tmp_path / "fuzz.pt"
    for v in variants:
        path.write_bytes(v)
        try:
            ck.load_checkpoint_model(str(path))
        except (ck.CheckpointError, ValueError) as exc:
            assert "fuzz.pt" in str(exc) or "checkpoint" in str(exc), str(exc)
    # A torch.save of something that is no model at all.
    torch.save({"format": "something else"}, str(path))
    with pytest.raises(ck.CheckpointError, match="fuzz.pt"):
        ck.load_checkpoint(str(path))
    assert len(variants) > 140


def test_onnx_files(tmp_path):
    pytest.importorskip("onnxruntime")
    from orchard_yolo.export import OnnxRunner
    rng = random.Random(6)
    variants = [b"", b"\x08", b"\x08\x07\x12\x04test"]
    variants += [bytes(rng.randrange(256) for _ in range(rng.randrange(1, 3000))) for _ in range(60)]
    path = tmp_path / "fuzz.onnx"
    for v in variants:
        path.write_bytes(v)
        with pytest.raises(ValueError, match="fuzz.onnx"):
            OnnxRunner(str(path), threads=1)


def test_label_and_list_files(tmp_path):
    rng = random.Random(7)
    lines = ["0 0.5 0.5 0.2 0.3", "0 1.5 0.5 0.2 0.3", "0 0.5", "a b c d e", "0 nan 0.5 0.2 0.2",
             "0 0.5 0.5 -0.2 0.3", "0 0.5 0.5 0.2 0.3 0.9 extra", "\x00\x01", "-1 0.5 0.5 0.1 0.1"]
    path = tmp_path / "fuzz.txt"
    refused = 0
    for k in range(200):
        text = "\n".join(rng.choice(lines) for _ in range(rng.randrange(1, 6)))
        path.write_text(text, encoding="latin-1")
        try:
            boxes = data.read_labels(str(path))
        except data.DatasetError as exc:
            refused += 1
            assert "fuzz.txt" in str(exc)
            continue
        arr = np.asarray(boxes, dtype=float).reshape(-1, 5)
        # What is accepted is a well-formed label: class >= 0, finite, normalised coordinates.
        assert np.all(np.isfinite(arr)) and np.all(arr[:, 0] >= 0)
        assert np.all((arr[:, 1:] >= 0) & (arr[:, 1:] <= 1))
    assert refused > 100
    # An image list naming files that are not there, or not images.
    (tmp_path / "not_an_image.jpg").write_bytes(b"\xff\xd8 not a jpeg")
    with pytest.raises(data.DatasetError, match="not_an_image.jpg"):
        data.load_image_rgb(str(tmp_path / "not_an_image.jpg"))
    with pytest.raises(data.DatasetError):
        data.load_image_rgb(str(tmp_path / "missing.jpg"))
