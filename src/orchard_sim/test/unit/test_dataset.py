"""make_dataset core (orchard_sim.dataset): YOLO labels, negatives, splits, test set, RGB-D, markers.

Tiny counts at 320x180 keep every export to a few seconds.
"""
import glob
import json
import os
import subprocess
import sys

import cv2
import numpy as np
import pytest
import yaml

from orchard_sim import dataset as ds
from orchard_sim.frame_truth import TreeBox

HERE = os.path.dirname(os.path.abspath(__file__))
PKG = os.path.abspath(os.path.join(HERE, "..", ".."))


def small_config(**kw):
    values = dict(train=10, negatives=5, test=5, val_fraction=0.2, images_per_world=5, width=320, height=180,
                  rgbd="png", rgbd_splits=("train", "valid", "test"))
    values.update(kw)
    return ds.DatasetConfig(**values)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("dataset"))
    cfg = small_config()
    counts = ds.export_dataset(cfg, out, progress=False)
    return cfg, out, counts


def truths(out, split=None):
    pattern = os.path.join(out, "truth", split or "*", "*.json")
    result = []
    for path in sorted(glob.glob(pattern)):
        with open(path) as f:
            result.append(json.load(f))
    return result


def label_lines(out, split, name):
    with open(os.path.join(out, "labels", split, name + ".txt")) as f:
        return [line.split() for line in f if line.strip()]


def test_labels_are_valid_yolo_boxes_of_labelled_trees(exported):
    cfg, out, _ = exported
    n_boxes = 0
    for t in truths(out):
        lines = label_lines(out, t["split"], t["name"])
        assert len(lines) == t["n_labels"]
        if not t["negative"]:
            assert lines, "%s: a positive image without a label" % t["name"]
        labelled = [r for r in t["trees"] if r["labelled"]]
        assert len(labelled) == len(lines)
        for line, rec in zip(lines, labelled):
            assert line[0] == "0"
            cx, cy, w, h = map(float, line[1:])
            assert 0.0 < w <= 1.0 and 0.0 < h <= 1.0
            assert 0.0 < cx < 1.0 and 0.0 < cy < 1.0
            # The box lies inside the image (clipped at the border, as annotators do).
            assert cx - w / 2 >= -1e-6 and cx + w / 2 <= 1 + 1e-6
            assert cy - h / 2 >= -1e-6 and cy + h / 2 <= 1 + 1e-6
            # ... and is the truth box of that tree, normalised.
            x0, y0, x1, y1 = rec["box_px"]
            np.testing.assert_allclose([cx, cy, w, h], [(x0 + x1) / 2 / cfg.width, (y0 + y1) / 2 / cfg.height,
                                                        (x1 - x0) / cfg.width, (y1 - y0) / cfg.height], atol=2e-6)
            assert rec["visible_fraction"] >= ds.LABEL_MIN_VISIBLE
            assert rec["in_image_fraction"] >= ds.LABEL_MIN_IN_IMAGE
            n_boxes += 1
        for rec in t["trees"]:
            assert rec["labelled"] == ds.label_decision(_box(rec), rec["in_image_fraction"],
                                                        ds.stream_intrinsics("color", cfg.width, cfg.height))[0]
    assert n_boxes > 0
    # The YOLO images are the paper's 416 x 416.
    for path in glob.glob(os.path.join(out, "images", "*", "*.jpg"))[:5]:
        assert cv2.imread(path).shape == (416, 416, 3)


def _box(rec):
    x0, y0, x1, y1 = rec["box_px"]
    return TreeBox(rec["tree_id"], x0, y0, x1, y1, rec["fully_in_view"], rec["in_depth_range"],
                   rec["visible_fraction"], rec["distance"], rec["height"], rec["pixel_count"])


def test_label_rule_skips_slivers_and_hidden_trees_but_keeps_border_cut_trees():
    intr = ds.stream_intrinsics("color", 1280, 720)
    border_cut = TreeBox(1, 0.0, 100.0, 300.0, 720.0, False, True, 0.9, 2.0, 2.5, pixel_count=40000)
    assert ds.label_decision(border_cut, 0.6, intr) == (True, "labelled")
    assert not ds.label_decision(border_cut, 0.05, intr)[0]                       # a sliver in the image
    hidden = TreeBox(2, 400.0, 100.0, 700.0, 600.0, True, True, 0.1, 6.0, 2.5, pixel_count=3000)
    assert not ds.label_decision(hidden, 1.0, intr)[0]                            # behind another tree
    tiny = TreeBox(3, 400.0, 100.0, 410.0, 600.0, True, True, 1.0, 9.0, 2.5, pixel_count=3000)
    assert not ds.label_decision(tiny, 1.0, intr)[0]                              # 10 px wide at 1280


def test_negatives_have_no_label_and_no_tree_pixels(exported):
    cfg, out, counts = exported
    negatives = [t for t in truths(out) if t["negative"]]
    assert len(negatives) == cfg.negatives == counts["train"]["negatives"] + counts["valid"]["negatives"]
    kinds = set()
    for t in negatives:
        assert label_lines(out, t["split"], t["name"]) == []
        assert t["trees"] == [] and t["n_labels"] == 0
        kinds.add(t["camera"]["pose_kind"])
    # Re-render them: not one pixel of the colour frame belongs to an orchard tree.
    for spec in [s for s in ds.plan_frames(cfg) if s.kind == "negative"]:
        sample = ds.render_sample(cfg, spec, want_rgbd=False)
        assert sample.owner.shape == (cfg.height, cfg.width)
        assert not np.any(sample.owner >= 0), spec.name
        assert sample.labels == []
    assert kinds <= {"edge_outward", "vegetation_down"}


def test_split_is_80_20_of_positives_and_negatives():
    specs = ds.plan_frames(ds.DatasetConfig())
    split = lambda s, k: sum(1 for x in specs if x.split == s and x.kind == k)  # noqa: E731
    assert (split("train", "positive"), split("valid", "positive")) == (640, 160)
    assert (split("train", "negative"), split("valid", "negative")) == (80, 20)
    assert split("test", "positive") == 214 and split("test", "negative") == 0
    assert len({s.name for s in specs}) == len(specs) == 1114


def test_exported_lists_match_the_split(exported):
    cfg, out, counts = exported
    listed = {}
    for split in ds.SPLITS:
        with open(os.path.join(out, split + ".txt")) as f:
            listed[split] = [line.strip() for line in f if line.strip()]
        assert len(listed[split]) == counts[split]["images"]
        for path in listed[split]:
            assert os.path.isabs(path) and os.path.exists(path)
            assert os.sep + os.path.join("images", split) + os.sep in path
    assert len(listed["valid"]) == round(0.2 * cfg.train) + round(0.2 * cfg.negatives) == 3
    assert len(listed["train"]) == 12 and len(listed["test"]) == 5
    with open(os.path.join(out, "classes.names")) as f:
        assert f.read().split() == ["apple_tree"]
    with open(os.path.join(out, "data.yaml")) as f:
        data = yaml.safe_load(f)
    assert data["nc"] == 1 and data["names"] == ["apple_tree"] and data["val"] == "valid.txt"
    with open(os.path.join(out, "orchard.data")) as f:
        dot_data = dict(line.strip().split("=", 1) for line in f if "=" in line)
    assert dot_data["classes"] == "1" and os.path.exists(dot_data["train"]) and os.path.exists(dot_data["names"])


def test_test_set_uses_other_seeds_another_day_and_leafless_trees(exported):
    cfg, out, _ = exported
    train = truths(out, "train") + truths(out, "valid")
    test = truths(out, "test")
    train_seeds = {t["world"]["seed"] for t in train}
    test_seeds = {t["world"]["seed"] for t in test}
    assert len(train_seeds) == 3 and len(test_seeds) == 1   # 15 images / 5 per world; 5 / 5
    assert not train_seeds & test_seeds
    assert {t["world"]["day"] for t in train} == {0}
    assert {t["world"]["day"] for t in test} == {7}
    assert {t["world"]["season"] for t in test} == {"leafless"}
    assert {t["world"]["season"] for t in train} == {"leafy"}
    for seed in train_seeds:
        assert os.path.exists(os.path.join(out, "worlds", "train_seed_%d.json" % seed))
    # Overlapping seed ranges are refused with the parameter named.
    with pytest.raises(ds.DatasetError, match="test_seed"):
        ds.DatasetConfig(train=100, negatives=0, images_per_world=10, seed=0, test_seed=5).validate()


def test_rgbd_png_round_trips_depth_and_camera_info(exported):
    cfg, out, _ = exported
    di = ds.stream_intrinsics("depth", cfg.width, cfg.height)
    specs = {s.name: s for s in ds.plan_frames(cfg)}
    checked = 0
    for t in [t for t in truths(out) if not t["negative"]][:4]:
        files = t["files"]
        mm = cv2.imread(os.path.join(out, files["depth"]), cv2.IMREAD_UNCHANGED)
        assert mm.dtype == np.uint16 and mm.shape == (di.height, di.width)
        sample = ds.render_sample(cfg, specs[t["name"]], want_rgbd=True)
        metres = mm.astype(np.float64) / 1000.0
        valid = sample.depth > 0
        assert np.count_nonzero(valid) > 100
        np.testing.assert_array_equal(mm > 0, valid)
        assert np.max(np.abs(metres[valid] - sample.depth[valid])) <= 0.0005 + 1e-6
        with open(os.path.join(out, files["depth_camera_info"])) as f:
            info = yaml.safe_load(f)
        assert info["header"]["frame_id"] == "camera_depth_optical_frame"
        assert (info["width"], info["height"]) == (di.width, di.height)
        np.testing.assert_allclose(np.reshape(info["K"], (3, 3)), di.K, rtol=1e-12)
        assert info["D"] == [0.0] * 5
        colour = cv2.imread(os.path.join(out, files["color"]))
        np.testing.assert_array_equal(colour[..., ::-1], sample.rgb)
        assert "depth_trees" in t and all("in_depth_range" in r and "full" in r for r in t["depth_trees"])
        checked += 1
    assert checked == 4


def test_rgbd_pcd_is_the_organized_cloud(tmp_path):
    cfg = small_config(train=2, negatives=0, test=1, rgbd="pcd", rgbd_splits=("test",))
    ds.export_dataset(cfg, str(tmp_path), progress=False)
    spec = [s for s in ds.plan_frames(cfg) if s.split == "test"][0]
    xyz, rgb = ds.read_pcd(str(tmp_path / "rgbd" / "test" / (spec.name + ".pcd")))
    sample = ds.render_sample(cfg, spec, want_rgbd=True)
    assert xyz.shape == sample.cloud.shape == (cfg.height, cfg.width, 3)
    np.testing.assert_array_equal(np.isnan(xyz), np.isnan(sample.cloud))
    ok = ~np.isnan(xyz[..., 2])
    assert ok.any()
    np.testing.assert_array_equal(xyz[ok], sample.cloud[ok])
    np.testing.assert_array_equal(rgb, sample.cloud_rgb)
    assert not glob.glob(str(tmp_path / "rgbd" / "train" / "*"))   # only the test split asked for


def test_interrupted_export_is_reported_incomplete(tmp_path):
    cfg = small_config(train=4, negatives=1, test=1, rgbd="none")

    def stop(done, total):
        if done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        ds.export_dataset(cfg, str(tmp_path), progress=False, on_frame=stop)
    status = ds.dataset_status(str(tmp_path))
    assert not status.complete and "incomplete" in status.message
    assert not (tmp_path / ds.COMPLETE_MARKER).exists()
    # No temporary file is left behind, and the images written so far are whole.
    assert not glob.glob(str(tmp_path / "**" / "*.tmp"), recursive=True)
    ds.export_dataset(cfg, str(tmp_path), progress=False)
    assert ds.dataset_status(str(tmp_path)).complete
    # A listed image that went missing makes it incomplete again.
    with open(tmp_path / "train.txt") as f:
        os.unlink(f.readline().strip())
    assert not ds.dataset_status(str(tmp_path)).complete


def test_command_line_help_and_check(tmp_path):
    env = dict(os.environ, PYTHONPATH=os.path.join(PKG, "src") + os.pathsep + os.environ.get("PYTHONPATH", ""))
    node = os.path.join(PKG, "nodes", "make_dataset")
    assert os.access(node, os.X_OK)
    r = subprocess.run([sys.executable, node, "--help"], capture_output=True, text=True, env=env)
    assert r.returncode == 0 and "--rgbd" in r.stdout and "--test-seed" in r.stdout
    (tmp_path / "images").mkdir()
    r = subprocess.run([sys.executable, node, "--check", str(tmp_path)], capture_output=True, text=True, env=env)
    assert r.returncode == 1 and "incomplete" in r.stdout
    r = subprocess.run([sys.executable, node, "--out", str(tmp_path / "x"), "--val-fraction", "1.5"],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 2 and "val_fraction" in r.stderr


def test_refuses_a_foreign_non_empty_folder(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(ds.DatasetError, match="not empty"):
        ds.export_dataset(small_config(train=1, negatives=0, test=0), str(tmp_path), progress=False)
    assert (tmp_path / "notes.txt").read_text() == "mine"


def _file_bytes(out):
    result = {}
    for sub in ("images", "labels", "truth", "rgbd", "worlds"):
        for path in glob.glob(os.path.join(out, sub, "**", "*"), recursive=True):
            if os.path.isfile(path):
                with open(path, "rb") as f:
                    result[os.path.relpath(path, out)] = f.read()
    return result


def test_same_seed_same_files_any_jobs_other_seed_other_images(tmp_path):
    cfg = small_config(train=4, negatives=2, test=2, rgbd="png", rgbd_splits=("test",))
    ds._CONTEXTS.clear()
    ds.export_dataset(cfg, str(tmp_path / "a"), progress=False)
    ds._CONTEXTS.clear()
    ds.export_dataset(cfg, str(tmp_path / "b"), progress=False, jobs=2)
    a, b = _file_bytes(str(tmp_path / "a")), _file_bytes(str(tmp_path / "b"))
    assert len(a) > 20 and sorted(a) == sorted(b)
    for name in a:
        assert a[name] == b[name], name
    other = small_config(train=4, negatives=2, test=2, rgbd="png", rgbd_splits=("test",), seed=50)
    ds.export_dataset(other, str(tmp_path / "c"), progress=False)
    c = _file_bytes(str(tmp_path / "c"))
    assert a["images/train/train_00000.jpg" if "images/train/train_00000.jpg" in a else
             "images/valid/train_00000.jpg"] != c.get("images/train/train_00000.jpg",
                                                      c.get("images/valid/train_00000.jpg"))


def test_make_dataset_refuses_an_out_path_that_is_a_file(tmp_path):
    import subprocess
    import sys
    target = tmp_path / "a_file"
    target.write_text("keep me")
    node = os.path.join(os.path.dirname(__file__), "..", "..", "nodes", "make_dataset")
    res = subprocess.run([sys.executable, node, "--out", str(target)], capture_output=True, text=True, timeout=120)
    assert res.returncode == 2
    assert "--out %s exists and is not a folder" % target in res.stderr
    assert target.read_text() == "keep me"
