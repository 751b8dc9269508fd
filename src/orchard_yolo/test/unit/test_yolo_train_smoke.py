"""Training smoke test on a tiny generated dataset: the loss decreases, checkpoints and curves are
written, an interrupted run resumes where it stopped."""
import json
import os

import pytest
import torch

from orchard_yolo import checkpoint as ck
from orchard_yolo.data import Augment, YoloDataset, collate, label_path
from orchard_yolo.train import TrainConfig, lr_at, train
from yolo_synthetic import make_dataset


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    return make_dataset(str(tmp_path_factory.mktemp("ds")), n_train=8, n_valid=4, n_test=4, size=64)


def _cfg(data, out, **kw):
    base = dict(model="yolov3-tiny", data=data, out=out, epochs=4, batch_size=4, lr=1e-3, img_size=64,
                progress=False, checkpoint_minutes=0, precision="fp32", threads=2,
                augment=Augment(flip_lr=0, hsv_h=0, hsv_s=0, hsv_v=0, scale=0, translate=0))
    base.update(kw)
    return TrainConfig(**base)


def test_dataset_reader_and_augmentation(data):
    ds = YoloDataset(data, "train", 64, augment=Augment(), seed=3)
    img, lab, path = ds[0]
    assert img.shape == (3, 64, 64) and img.dtype.name == "float32" and lab.shape[1] == 5
    assert label_path(path).endswith(os.path.join("labels", "train", "train_000.txt"))
    again = ds[0]
    assert (again[0] == img).all()             # draws depend on (seed, epoch, index) only
    imgs, targets, _ = collate([ds[0], ds[1]])
    assert imgs.shape == (2, 3, 64, 64) and targets.shape[1] == 6
    assert set(targets[:, 0].tolist()) <= {0.0, 1.0}


def test_loss_decreases_and_outputs_written(data, tmp_path):
    out = str(tmp_path / "run")
    logs = []
    torch.manual_seed(0)
    hist = train(_cfg(data, out), log=logs.append)
    assert [h["epoch"] for h in hist] == [1, 2, 3, 4]
    assert hist[-1]["loss"] < hist[0]["loss"]
    for name in ("last.pt", "best.pt", "history.json", "curves.png"):
        assert os.path.exists(os.path.join(out, name)), name
    assert json.load(open(os.path.join(out, "history.json")))[-1]["epoch"] == 4
    assert ck.load_checkpoint(os.path.join(out, "last.pt"))["epoch"] == 4
    assert all(h["val_map50"] is not None for h in hist)


def test_interrupted_run_resumes_without_losing_batches(data, tmp_path):
    full = train(_cfg(data, str(tmp_path / "full"), epochs=2), log=lambda s: None)
    out = str(tmp_path / "cut")
    part = train(_cfg(data, out, epochs=2), log=lambda s: None, on_batch=lambda e, b: (e, b) == (0, 1))
    assert part == []                                       # stopped inside epoch 1
    state = ck.load_checkpoint(os.path.join(out, "last.pt"))
    assert (state["epoch"], state["batches_done"]) == (0, 1)
    logs = []
    hist = train(_cfg(data, out, epochs=2), resume=True, log=logs.append)
    assert any("resuming" in l and "batch 1" in l for l in logs)
    assert [h["epoch"] for h in hist] == [1, 2]
    # same batches, same order, same updates as the uninterrupted run
    assert hist[-1]["loss"] == pytest.approx(full[-1]["loss"], rel=1e-3)
    a = ck.load_checkpoint(os.path.join(out, "last.pt"))["state_dict"]
    b = ck.load_checkpoint(str(tmp_path / "full" / "last.pt"))["state_dict"]
    assert max((a[k].float() - b[k].float()).abs().max().item() for k in a) < 1e-3


def test_lr_schedule():
    c = TrainConfig(data="x", epochs=10, lr=1e-3, lr_schedule="cosine", warmup_epochs=1, lr_final_ratio=0.1)
    assert lr_at(c, 0.5) == pytest.approx(5e-4)
    assert lr_at(c, 1.0) == pytest.approx(1e-3)
    assert lr_at(c, 10.0) == pytest.approx(1e-4)
    assert lr_at(TrainConfig(data="x"), 500) == 1e-4            # the paper's constant 1e-4


def test_yolov3_pipeline_smoke(data, tmp_path):
    """YOLOv3 (full) is too slow to train on this CPU; its pipeline must still work end to end:
    a training step, the checkpoint, ONNX export matching PyTorch, evaluation."""
    import numpy as np
    from orchard_yolo.evaluate import evaluate_runner
    from orchard_yolo.export import OnnxRunner, export_onnx
    from orchard_yolo.model import load_model
    out = str(tmp_path / "v3")
    hist = train(_cfg(data, out, model="yolov3", epochs=1, batch_size=2, max_batches=1, limit_val=2),
                 log=lambda s: None)
    assert len(hist) == 1 and np.isfinite(hist[0]["loss"])
    model = load_model(None, os.path.join(out, "best.pt"))
    assert model.summary()["layers"] == 107
    x = np.random.default_rng(0).random((1, 3, 64, 64), dtype=np.float32)
    with torch.no_grad():
        ref = model(torch.from_numpy(x)).numpy()
    runner = OnnxRunner(export_onnx(model, None, 64), threads=2)
    assert np.abs(runner.predict(x)[..., :4] - ref[..., :4]).max() < 1e-3
    from orchard_yolo.detect import DetectorConfig
    res = evaluate_runner(runner, data, "test", DetectorConfig(img_size=64), limit=2, warmup=0)
    assert res["images"] == 2 and res["fps"] > 0 and "iou_0.75" in res
