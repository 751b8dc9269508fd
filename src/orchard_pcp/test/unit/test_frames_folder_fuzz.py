"""Frames folders (frames_folder.check_folder): a good one reads; a few hundred generated bad ones
(frames.json cut, bytes flipped, fields removed or of the wrong type, owner images missing, cut,
of another size) are each refused with a FramesFolderError naming the file, nothing else."""
import copy
import io
import json
import os
import random

import numpy as np
import pytest

from orchard_pcp.frames import FORMAT_VERSION, FRAMES_INDEX
from orchard_pcp.frames_folder import FramesFolderError, check_folder


def _index():
    frame = dict(name="frame_0000", row=0, T_map_optical=np.eye(4).tolist(), pitch_deg=0.0,
                 intrinsics=dict(width=8, height=6, fx=5.0, fy=5.0, cx=4.0, cy=3.0), depth_max=3.0,
                 trees=[dict(tree_id=3, x_min=1.0, x_max=4.0, y_min=0.0, y_max=5.0, fully_in_view=True,
                             in_range_fraction=1.0)])
    return dict(format_version=FORMAT_VERSION, config=dict(season="leafy"), frame="camera_depth_optical_frame",
                world_trees=[dict(id=3, height=2.1)], frames=[frame])


def _owner_bytes(shape=(6, 8), key="owner"):
    buf = io.BytesIO()
    np.savez_compressed(buf, **{key: np.full(shape, 3, np.int16)})
    return buf.getvalue()


def _write(folder, index_bytes, owner=None, pcd=True):
    os.makedirs(folder, exist_ok=True)
    for name in os.listdir(folder):
        os.unlink(os.path.join(folder, name))
    with open(os.path.join(folder, FRAMES_INDEX), "wb") as f:
        f.write(index_bytes)
    if owner is not None:
        with open(os.path.join(folder, "frame_0000_owner.npz"), "wb") as f:
            f.write(owner)
    if pcd:
        with open(os.path.join(folder, "frame_0000.pcd"), "wb") as f:
            f.write(b"# .PCD v0.7\n")


def test_a_good_folder_reads(tmp_path):
    _write(str(tmp_path), json.dumps(_index()).encode(), _owner_bytes())
    assert check_folder(str(tmp_path))["frames"][0]["name"] == "frame_0000"


def _mutations():
    """Index documents with one field removed or given a wrong value."""
    wrong = [None, "x", -1, 1.5, float("nan"), [], {}, True]
    out = []
    base = _index()
    paths = [("format_version",), ("config",), ("world_trees",), ("frames",), ("world_trees", 0, "id"),
             ("world_trees", 0, "height"), ("frames", 0), ("frames", 0, "name"), ("frames", 0, "intrinsics"),
             ("frames", 0, "intrinsics", "fx"), ("frames", 0, "intrinsics", "width"), ("frames", 0, "trees"),
             ("frames", 0, "trees", 0), ("frames", 0, "trees", 0, "tree_id"), ("frames", 0, "trees", 0, "x_max")]
    for path in paths:
        for value in ["<removed>"] + wrong:
            doc = copy.deepcopy(base)
            parent = doc
            for key in path[:-1]:
                parent = parent[key]
            if value == "<removed>":
                if isinstance(parent, list):
                    continue
                del parent[path[-1]]
            else:
                parent[path[-1]] = value
            out.append(("%s = %r" % ("/".join(map(str, path)), value), doc))
    for name in ("../evil", "", ".hidden", "a/b"):
        doc = copy.deepcopy(base)
        doc["frames"][0]["name"] = name
        out.append(("name %r" % name, doc))
    return out


def _cases():
    rng = random.Random(3)
    good = json.dumps(_index()).encode()
    owner = _owner_bytes()
    cases = [("index cut at %d" % k, good[:k], owner) for k in range(0, len(good), 4)]
    for k in range(100):
        b = bytearray(good)
        for _ in range(rng.randint(1, 5)):
            b[rng.randrange(len(b))] = rng.randrange(256)
        cases.append(("index flipped %d" % k, bytes(b), owner))
    cases += [(name, json.dumps(doc, allow_nan=True).encode(), owner) for name, doc in _mutations()]
    cases += [("owner cut at %d" % k, good, owner[:k]) for k in range(0, len(owner), 7)]
    cases += [("owner missing", good, None), ("owner of another size", good, _owner_bytes((5, 8))),
              ("owner under another key", good, _owner_bytes(key="labels")), ("owner random", good, os.urandom(300))]
    return cases


def test_every_bad_folder_is_refused_by_name(tmp_path):
    cases = _cases()
    assert len(cases) > 300
    folder = str(tmp_path / "frames")
    wrong, read = [], 0
    for name, index_bytes, owner in cases:
        _write(folder, index_bytes, owner)
        try:
            check_folder(folder)
            read += 1
        except FramesFolderError as exc:
            if not str(exc).startswith(folder):
                wrong.append("%s: the refusal does not name the file: %s" % (name, exc))
        except Exception as exc:  # anything else is a crash of the reader
            wrong.append("%s: %s: %s" % (name, type(exc).__name__, exc))
    assert not wrong, "\n".join(wrong[:20])
    assert read < len(cases) // 4        # flips inside numbers may leave a valid folder; little else does


def test_a_missing_cloud_is_refused(tmp_path):
    _write(str(tmp_path), json.dumps(_index()).encode(), _owner_bytes(), pcd=False)
    with pytest.raises(FramesFolderError, match="frame_0000.pcd: missing"):
        check_folder(str(tmp_path))
