"""One default per parameter: the YAML files equal the dataclasses; the command lines run."""
import json
import os

import pytest
import yaml
from orchard_plumbing.params import ConfigError, defaults, read_params

from orchard_yolo.cli import CONFIG_DIR, evaluate_main, export_main, info_main
from orchard_yolo.data import Augment
from orchard_yolo.detect import DetectorConfig
from orchard_yolo.height import HeightConfig
from orchard_yolo.model import build_model
from orchard_yolo.node_params import YoloNodeParams
from orchard_yolo.checkpoint import save_model
from orchard_yolo.train import TrainConfig
from yolo_synthetic import make_dataset


def _yaml(name):
    with open(os.path.join(CONFIG_DIR, name)) as f:
        return yaml.safe_load(f)


def test_node_yaml_blocks_equal_dataclasses_and_keys():
    y = _yaml("yolo_detector.yaml")
    assert y.pop("detector") == DetectorConfig().to_dict()
    assert y.pop("height") == HeightConfig().to_dict()
    table = defaults(YoloNodeParams)
    del table["detector"], table["height"]
    assert y == table


def test_node_table_refuses_a_misspelt_key_by_name():
    with pytest.raises(ConfigError, match="~image_queu.*image_queue"):
        read_params(YoloNodeParams, {"image_queu": 3}, prefix="~")
    with pytest.raises(ConfigError, match="~threads"):
        read_params(YoloNodeParams, {"threads": "2"}, prefix="~")
    with pytest.raises(ConfigError, match="~detector/img_sise"):
        DetectorConfig.from_dict({"img_sise": 416}, prefix="~detector/")
    p = read_params(YoloNodeParams, _yaml("yolo_detector.yaml"), prefix="~")
    assert p.image_queue == 3 and DetectorConfig.from_dict(p.detector) == DetectorConfig()


def test_train_yaml_equals_dataclass():
    y = _yaml("train.yaml")
    aug = y.pop("augment")
    d = TrainConfig().to_dict()
    assert aug == d.pop("augment") == Augment().__dict__
    assert y == d


def test_info_and_evaluate_and_export(tmp_path, capsys):
    assert info_main([]) == 0
    assert "61523734" in capsys.readouterr().out
    data = make_dataset(str(tmp_path / "ds"), n_train=2, n_valid=1, n_test=2, size=64)
    w = str(tmp_path / "m.pt")
    save_model(w, build_model("yolov3-tiny"))
    js = str(tmp_path / "e.json")
    for runtime in ("torch", "onnxruntime"):
        assert evaluate_main(["--weights", w, "--data", data, "--img-size", "64", "--runtime", runtime,
                              "--json", js, "--quiet"]) == 0
        out = json.load(open(js))
        assert set(out["report"]) >= {"iou_0.25", "iou_0.50", "iou_0.75", "fps", "layers", "parameters"}
        assert out["report"]["layers"] == 24
    assert "IoU 50" in capsys.readouterr().out
    assert export_main(["--weights", w, "--onnx", str(tmp_path / "m.onnx"), "--darknet", str(tmp_path / "m.weights"),
                        "--compact", str(tmp_path / "c.pt"), "--img-size", "64"]) == 0
    for f in ("m.onnx", "m.weights", "c.pt"):
        assert (tmp_path / f).exists()
    assert evaluate_main(["--weights", w, "--data", "/nonexistent", "--quiet"]) == 2


def test_a_malformed_cfg_and_a_file_that_is_no_onnx_are_refused_by_name(tmp_path, capsys):
    cfg = tmp_path / "bad.cfg"
    cfg.write_text("[net]\nwidth=abc\n[convolutional]\nfilters=x\n")
    assert info_main([str(cfg)]) == 2
    err = capsys.readouterr().err
    assert "info: error: %s" % cfg in err and "width='abc' is not an integer" in err
    onnx = tmp_path / "bad.onnx"
    onnx.write_bytes(bytes(range(100)))
    data = make_dataset(str(tmp_path / "ds"), n_train=1, n_valid=1, n_test=1, size=64)
    assert evaluate_main(["--weights", str(onnx), "--data", data, "--quiet"]) == 2
    assert "bad.onnx is not an ONNX model onnxruntime can load" in capsys.readouterr().err


def test_export_refuses_a_device_or_a_link_before_writing(tmp_path, capsys):
    w = str(tmp_path / "m.pt")
    save_model(w, build_model("yolov3-tiny"))
    link = tmp_path / "link.pt"
    link.symlink_to(tmp_path / "elsewhere.pt")
    targets = [str(link)] + (["/dev/full"] if os.path.exists("/dev/full") else [])
    for target in targets:
        assert export_main(["--weights", w, "--compact", target, "--img-size", "64"]) == 2
        assert "refusing to write %s" % target in capsys.readouterr().err
    assert link.is_symlink() and not (tmp_path / "elsewhere.pt").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.pt", "m.pt"]
