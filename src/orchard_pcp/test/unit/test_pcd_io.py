"""PCD writer / reader: organized clouds, NaN, PCL's binary_compressed (LZF) layout."""
import os
import shutil
import subprocess

import numpy as np
import pytest

from orchard_pcp import pcd_io


def sample_cloud(h=12, w=17, seed=0):
    rng = np.random.default_rng(seed)
    xyz = rng.normal(size=(h, w, 3)).astype(np.float32)
    xyz[rng.random((h, w)) < 0.4] = np.nan     # invalid pixels
    xyz[:3] = np.nan                           # a long NaN run (sky) for the compressor
    return xyz


@pytest.mark.parametrize("compressed", [True, False])
def test_round_trip(tmp_path, compressed):
    xyz = sample_cloud()
    path = str(tmp_path / "c.pcd")
    pcd_io.write_pcd(path, xyz, compressed=compressed)
    back = pcd_io.read_pcd(path)
    assert back.shape == xyz.shape
    np.testing.assert_array_equal(np.isnan(back), np.isnan(xyz))
    ok = ~np.isnan(xyz)
    np.testing.assert_array_equal(back[ok], xyz[ok])


def test_lzf_round_trip_and_compresses_runs():
    data = (np.full(10000, np.nan, np.float32).tobytes() + np.arange(1000, dtype=np.float32).tobytes()
            + np.full(5000, 1.5, np.float32).tobytes())
    comp = pcd_io._lzf_compress(data)
    assert len(comp) < len(data) / 3
    assert pcd_io._lzf_decompress(comp, len(data)) == data
    odd = b"abc"
    assert pcd_io._lzf_decompress(pcd_io._lzf_compress(odd), 3) == odd


def test_unorganized(tmp_path):
    pts = np.arange(30, dtype=np.float32).reshape(10, 3)
    path = str(tmp_path / "u.pcd")
    pcd_io.write_pcd(path, pts)
    back = pcd_io.read_pcd(path)
    assert back.shape == (1, 10, 3)
    np.testing.assert_array_equal(back.reshape(-1, 3), pts)


def _pcp_cli():
    for prefix in os.environ.get("CMAKE_PREFIX_PATH", "").split(":"):
        exe = os.path.join(prefix, "lib", "orchard_pcp", "pcp_cli")
        if prefix and os.access(exe, os.X_OK):
            return exe
    return shutil.which("pcp_cli")


@pytest.mark.skipif(_pcp_cli() is None, reason="pcp_cli not built")
def test_pcl_reads_our_compressed_files(tmp_path):
    import json
    xyz = sample_cloud(48, 64)
    path = str(tmp_path / "c.pcd")
    pcd_io.write_pcd(path, xyz, compressed=True)
    out = subprocess.run([_pcp_cli(), path], check=True, stdout=subprocess.PIPE).stdout
    doc = json.loads(out)
    assert doc["input_points"] == 48 * 64
    assert doc["stages"][0]["points"] == int(np.isfinite(xyz[..., 0]).sum())
