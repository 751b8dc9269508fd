"""PyTorch-YOLOv3's layers where they differ from Darknet's: the zero-padded stride-1 maxpool and
the black, centred, nearest-neighbour square input, offered so its models give the same boxes."""
import numpy as np
import pytest
import torch
import torch.nn as nn
import torch.nn.functional as F

from orchard_yolo.detect import DetectorConfig, detect, preprocess, unmap_boxes
from orchard_yolo.model import MaxPoolDarknet, build_model, load_model, set_maxpool_padding


def pytorchyolo_maxpool():
    """PyTorch-YOLOv3's create_modules for [maxpool] size=2 stride=1."""
    return nn.Sequential(nn.ZeroPad2d((0, 1, 0, 1)), nn.MaxPool2d(kernel_size=2, stride=1, padding=0))


def pytorchyolo_input(image, img_size):
    """PyTorch-YOLOv3's detect_image input: imgaug's PadToAspectRatio(1.0, center-center) pads with
    zeros (the smaller half before), ToTensor, then F.interpolate(mode="nearest")."""
    h, w = image.shape[:2]
    side = max(h, w)
    top, left = (side - h) // 2, (side - w) // 2
    padded = np.pad(image, ((top, side - h - top), (left, side - w - left), (0, 0)))
    t = torch.from_numpy(padded).permute(2, 0, 1).float() / 255.0
    return F.interpolate(t.unsqueeze(0), size=img_size, mode="nearest").squeeze(0).numpy()


def test_zero_padded_maxpool_is_pytorchyolos():
    x = torch.randn(2, 8, 13, 13) - 0.5          # negative activations at the edge tell them apart
    ours = MaxPoolDarknet(2, 1, padding="zeros")
    assert torch.equal(ours(x), pytorchyolo_maxpool()(x))
    darknet = MaxPoolDarknet(2, 1)(x)
    assert not torch.equal(darknet, ours(x))
    assert torch.equal(darknet[..., :-1, :-1], ours(x)[..., :-1, :-1])   # only the last row and column


def test_maxpool_padding_on_a_whole_model(tmp_path):
    torch.manual_seed(0)
    m = build_model("yolov3-tiny").eval()
    x = torch.rand(1, 3, 64, 64)
    with torch.no_grad():
        a = m(x)
        b = set_maxpool_padding(m, "zeros")(x)
        c = set_maxpool_padding(m, "darknet")(x)
    assert torch.equal(a, c) and not torch.equal(a, b)
    with pytest.raises(ValueError, match="maxpool padding 'same'"):
        load_model("yolov3-tiny", None, maxpool_padding="same")


@pytest.mark.parametrize("shape", [(720, 1280), (480, 640), (481, 640), (640, 477), (100, 100)])
def test_pytorchyolo_resize_gives_its_input_to_the_bit(shape):
    img = np.random.default_rng(shape[0]).integers(0, 256, shape + (3,), dtype=np.uint8)
    chw, tr = preprocess(img, 416, "pytorchyolo")
    assert np.array_equal(chw, pytorchyolo_input(img, 416))
    # A box maps back onto the pixels it covers in the original image.
    h, w = shape
    box = np.array([[0.1 * w, 0.2 * h, 0.6 * w, 0.9 * h, 0.9, 0]], np.float32)
    fwd = box.copy()
    fwd[:, [0, 2]] = box[:, [0, 2]] * tr.scale_x + tr.pad_x
    fwd[:, [1, 3]] = box[:, [1, 3]] * tr.scale_y + tr.pad_y
    assert np.allclose(unmap_boxes(fwd, tr)[:, :4], box[:, :4], atol=1e-3)


def test_detect_runs_with_the_pytorchyolo_input():
    torch.manual_seed(0)
    m = build_model("yolov3-tiny").eval()
    img = np.random.default_rng(3).integers(0, 256, (72, 128, 3), dtype=np.uint8)
    det = detect(m, img, DetectorConfig(img_size=64, conf_threshold=0.0, resize_mode="pytorchyolo"))
    assert det.shape[1] == 6 and len(det) > 0
    assert det[:, [0, 2]].max() <= 128 and det[:, [1, 3]].max() <= 72
