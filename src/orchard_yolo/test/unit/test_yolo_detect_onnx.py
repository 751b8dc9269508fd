"""detect() and the fast path: batch-norm folding, ONNX Runtime matching PyTorch, int8 export."""
import numpy as np
import pytest
import torch

from orchard_yolo.detect import DetectorConfig, DetectorConfigError, detect, preprocess, unmap_boxes
from orchard_yolo.export import OnnxRunner, export_onnx, fold_batchnorm, quantize_int8
from yolo_synthetic import confident_tiny

SIZE = 128


@pytest.fixture(scope="module")
def tiny():
    return confident_tiny(0)


@pytest.fixture(scope="module")
def onnx_bytes(tiny):
    return export_onnx(tiny, None, SIZE)


def test_fold_batchnorm_same_outputs(tiny):
    x = torch.rand(2, 3, SIZE, SIZE)
    with torch.no_grad():
        a, b = tiny(x), fold_batchnorm(tiny)(x)
    assert (a - b).abs().max().item() < 1e-3
    assert not any(isinstance(m, torch.nn.BatchNorm2d) for m in fold_batchnorm(tiny).modules())


def test_onnxruntime_matches_pytorch(tiny, onnx_bytes):
    x = torch.rand(1, 3, SIZE, SIZE)
    with torch.no_grad():
        ref = tiny(x).numpy()
    out = OnnxRunner(onnx_bytes, threads=2).predict(x.numpy())
    assert out.shape == ref.shape
    assert np.abs(out[..., :4] - ref[..., :4]).max() < 1e-3
    assert np.abs(out[..., 4:] - ref[..., 4:]).max() < 1e-4


def test_detect_identical_boxes_on_both_runtimes(tiny, onnx_bytes):
    rng = np.random.default_rng(0)
    img = rng.integers(0, 255, (90, 160, 3), dtype=np.uint8)
    cfg = DetectorConfig(img_size=SIZE, conf_threshold=0.3)
    a = detect(tiny, img, cfg)
    b = detect(OnnxRunner(onnx_bytes, threads=2), img, cfg)
    assert len(a) > 0 and a.shape == b.shape
    # the same boxes (near-equal scores of a random network may swap their order)
    diff = np.abs(a[:, None, :5] - b[None, :, :5]).max(axis=2)
    assert diff.min(axis=1).max() < 1e-3
    assert np.all(a[:, [0, 2]] >= 0) and np.all(a[:, [0, 2]] <= 160) and np.all(a[:, [1, 3]] <= 90)


def test_preprocess_modes_and_unmapping():
    img = np.zeros((100, 200, 3), np.uint8)
    chw, tr = preprocess(img, 64, "stretch")
    assert chw.shape == (3, 64, 64) and (tr.scale_x, tr.scale_y) == (0.32, 0.64)
    chw, tr = preprocess(img, 64, "letterbox")
    assert (tr.scale_x, tr.pad_y) == (0.32, 16.0) and chw[0, 0, 0] == pytest.approx(114 / 255)
    det = np.array([[0, 16, 32, 48, 0.9, 0]], np.float32)
    assert np.allclose(unmap_boxes(det, tr)[0, :4], [0, 0, 100, 100])
    with pytest.raises(ValueError, match="RGB uint8"):
        preprocess(np.zeros((10, 10), np.uint8), 64)
    with pytest.raises(DetectorConfigError, match="img_size"):
        DetectorConfig(img_size=100).validate()
    with pytest.raises(DetectorConfigError, match="resize_mode"):
        DetectorConfig(resize_mode="crop").validate()


def test_int8_quantization_runs(tiny, tmp_path):
    fp32 = str(tmp_path / "m.onnx")
    export_onnx(tiny, fp32, SIZE)
    calib = [np.random.default_rng(k).random((1, 3, SIZE, SIZE), dtype=np.float32) for k in range(2)]
    out, excluded = quantize_int8(fp32, str(tmp_path / "m.int8.onnx"), calib)
    assert len(excluded) == 3                       # the first and the two head convolutions stay float
    pred = OnnxRunner(out, threads=2).predict(calib[0])
    assert pred.shape == (1, 3 * (4 * 4 + 8 * 8), 6) and np.all(np.isfinite(pred))
    assert (tmp_path / "m.int8.onnx").stat().st_size < 0.4 * (tmp_path / "m.onnx").stat().st_size
