"""evaluate --dataset on a make_dataset --rgbd export: conversion to the evaluation folder and scoring.

A tiny export (2 worlds x 2 test images at 320x180, short trees so that some are whole in view)
is made once by orchard_sim's own make_dataset core.
"""
import json
import os
import subprocess
import sys

import cv2
import numpy as np
from orchard_plumbing.camera import PinholeCamera
import pytest

from orchard_pcp import evaluate as ev
from orchard_pcp import export_frames as xf
from orchard_pcp.frames_folder import load_index, load_owner
from orchard_pcp.pcd_io import read_pcd

HERE = os.path.dirname(os.path.abspath(__file__))
EVALUATE = os.path.abspath(os.path.join(HERE, "..", "..", "scripts", "evaluate"))


def export(out, rgbd="png", **kw):
    from orchard_sim import dataset as ds
    values = dict(train=0, negatives=0, test=4, images_per_world=2, width=320, height=180, rgbd=rgbd,
                  test_seed=303, test_days=(5,), test_season="leafless", shadows=False,
                  world=dict(rows=2, trees_per_row=3, height_min=1.5, height_max=1.7))
    values.update(kw)
    ds.export_dataset(ds.DatasetConfig(**values), out, progress=False)
    return out


@pytest.fixture(scope="module")
def png_export(tmp_path_factory):
    return export(str(tmp_path_factory.mktemp("export")))


@pytest.fixture(scope="module")
def converted(png_export, tmp_path_factory):
    out = str(tmp_path_factory.mktemp("frames"))
    return xf.convert_export(png_export, out), out


def truth_of(export_dir, name):
    with open(os.path.join(export_dir, "truth", "test", name + ".json")) as f:
        return json.load(f)


def test_export_has_what_the_scoring_needs(png_export):
    t = truth_of(png_export, "test_00000")
    assert xf.missing_for_scoring(t) == []
    with np.load(os.path.join(png_export, t["files"]["depth_owner"])) as z:
        owner = z["owner"]
    assert owner.shape == (180, 320)
    # Every tree with a depth box owns pixels of the depth owner image, and only those.
    boxed = {r["tree_id"] for r in t["depth_trees"] if r["pixel_count"] > 0}
    assert set(np.unique(owner[owner >= 0]).tolist()) == boxed
    assert all(0.0 <= r["in_range_fraction"] <= 1.0 for r in t["depth_trees"])


def test_depth_to_cloud_is_the_nodelets_arithmetic():
    intr = PinholeCamera(4, 3, 2.0, 4.0, 1.5, 1.0)
    depth = np.array([[0, 1000, 2000, 65535], [50, 1500, 3000, 10000], [10001, 2500, 500, 99]], np.uint16)
    c = xf.depth_to_cloud(depth, intr)
    assert c.dtype == np.float32 and c.shape == (3, 4, 3)
    invalid = np.isnan(c[..., 2])
    # 0 (no depth), under 0.1 m and over 10 m are invalid; 10 m itself is valid.
    assert invalid.tolist() == [[True, False, False, True], [True, False, False, False], [True, False, False, True]]
    assert np.allclose(c[1, 2], [(2 - 1.5) / 2.0 * 3.0, 0.0, 3.0])
    assert np.allclose(c[0, 1], [(1 - 1.5) / 2.0 * 1.0, (0 - 1.0) / 4.0 * 1.0, 1.0])
    with pytest.raises(xf.ExportError):
        xf.depth_to_cloud(depth, PinholeCamera(5, 3, 2.0, 4.0, 1.5, 1.0))


def test_conversion_writes_the_evaluation_folder(png_export, converted):
    from orchard_sim.depth_noise import depth_to_cloud as sim_depth_to_cloud
    doc, out = converted
    assert load_index(out)["frames"] == doc["frames"]
    assert [r["name"] for r in doc["frames"]] == ["test_%05d" % i for i in range(4)]
    assert doc["config"]["season"] == "leafless" and doc["config"]["world_seeds"] == [303, 304]
    # Two worlds: tree ids kept apart (world 304's trees are 1000 + id).
    ids = sorted(t["id"] for t in doc["world_trees"])
    assert len(ids) == 12 and ids[:6] == list(range(6)) and ids[6:] == [1000 + i for i in range(6)]
    valid = 0
    for rec in doc["frames"]:
        t = truth_of(png_export, rec["name"])
        offset = 0 if t["world"]["seed"] == 303 else 1000
        assert [b["tree_id"] for b in rec["trees"]] == [offset + r["tree_id"] for r in t["depth_trees"]]
        # The cloud: the depth PNG back-projected with the camera_info's K (= the simulator's cloud
        # of the mm-rounded depth).
        depth = cv2.imread(os.path.join(png_export, t["files"]["depth"]), cv2.IMREAD_ANYDEPTH)
        cloud = read_pcd(os.path.join(out, rec["name"] + ".pcd"))
        d = t["intrinsics"]["depth"]
        expect = sim_depth_to_cloud(depth, PinholeCamera.from_fields(d))
        assert cloud.shape == (180, 320, 3)
        assert np.array_equal(np.isnan(cloud[..., 2]), np.isnan(expect[..., 2]) | (expect[..., 2] < 0.1))
        ok = ~np.isnan(cloud[..., 2])
        valid += ok.sum()
        assert np.allclose(cloud[ok], expect[ok], atol=1e-5)
        owner = load_owner(out, rec)
        assert set(np.unique(owner[owner >= 0]).tolist()) <= {b["tree_id"] for b in rec["trees"]}
    assert valid > 10000


def test_a_perfect_cluster_of_each_full_tree_scores_tp_and_the_heights_are_exact(converted):
    """Clusters made of each full tree's own pixels, with the true height: every one is a TP, no FN
    inside the ROI, zero height error; a cluster of the ground is a FP."""
    doc, out = converted
    truth = {t["id"]: t["height"] for t in doc["world_trees"]}
    cfg = ev.MatchConfig(roi_half_angle_x_deg=60.0, roi_half_angle_y_deg=60.0)
    results, work = {}, os.path.join(out, "dump")
    os.makedirs(work, exist_ok=True)
    full_total = 0
    for rec in doc["frames"]:
        cloud = read_pcd(os.path.join(out, rec["name"] + ".pcd"))
        owner = load_owner(out, rec)
        full = [b["tree_id"] for b in rec["trees"] if ev.is_full(b, cfg)]
        full_total += len(full)
        clusters, pts, ids = [], [], []
        for cid, tree in enumerate(full + [-1]):
            sel = (owner == tree) & ~np.isnan(cloud[..., 2])
            p = cloud[sel]
            clusters.append(dict(id=cid, accepted=True, height=truth.get(tree, 1.0), points=len(p)))
            pts.append(p)
            ids.append(np.full(len(p), cid))
        rec_bin = np.concatenate([np.concatenate(pts), np.concatenate(ids)[:, None]], axis=1).astype(np.float32)
        rec_bin.tofile(os.path.join(work, rec["name"] + "_clusters.bin"))
        results[rec["name"]] = dict(clusters=clusters)
    assert full_total >= 2, "the tiny export should show whole trees"
    frames, truth_h, seen = ev.evaluate_folder(out, results, work, cfg)
    s = ev.summarise(frames, truth_h, seen)
    assert s["tp"] == full_total and s["fn"] == 0 and s["fp"] == len(doc["frames"])
    assert s["height"]["trees_detected"] >= 1 and s["height"]["mean_error_cm"] < 1e-6


def test_the_conversion_is_reused_and_a_pcd_export_gives_the_same_clouds(png_export, converted, tmp_path):
    doc, out = converted
    before = os.path.getmtime(os.path.join(out, "frames.json"))
    assert xf.convert_export(png_export, out) == doc
    assert os.path.getmtime(os.path.join(out, "frames.json")) == before
    pcd_doc = xf.convert_export(export(str(tmp_path / "pcd"), rgbd="pcd"), str(tmp_path / "frames"))
    assert [r["trees"] for r in pcd_doc["frames"]] == [r["trees"] for r in doc["frames"]]
    for rec in doc["frames"]:
        a = read_pcd(os.path.join(out, rec["name"] + ".pcd"))
        b = read_pcd(str(tmp_path / "frames" / (rec["name"] + ".pcd")))
        ok = ~np.isnan(a[..., 2]) & ~np.isnan(b[..., 2])
        # The PNG holds millimetres: the pcd export's float depth differs by < 0.5 mm.
        assert ok.sum() > 200 and np.nanmax(np.abs(a[ok, 2] - b[ok, 2])) <= 0.0005 + 1e-6


def test_an_export_without_the_owner_is_refused_naming_it(png_export, tmp_path):
    import shutil
    old = str(tmp_path / "old")
    shutil.copytree(png_export, old)
    for name in os.listdir(os.path.join(old, "truth", "test")):
        path = os.path.join(old, "truth", "test", name)
        with open(path) as f:
            t = json.load(f)
        t["files"].pop("depth_owner")
        with open(path, "w") as f:
            json.dump(t, f)
    with pytest.raises(xf.ExportError, match="depth_owner"):
        xf.convert_export(old, str(tmp_path / "frames"))
    r = subprocess.run([sys.executable, EVALUATE, "--dataset", old, "--work", str(tmp_path / "w")],
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert r.returncode == 2 and "depth_owner" in r.stderr
    r = subprocess.run([sys.executable, EVALUATE, "--dataset", str(tmp_path)], stdout=subprocess.PIPE,
                       stderr=subprocess.PIPE, text=True)
    assert r.returncode == 2 and "neither" in r.stderr
