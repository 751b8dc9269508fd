"""Reading a folder of evaluation frames (frames.py writes it, export_frames converts a make_dataset
export to it) with every part checked: frames.json must be JSON of the layout frames.py writes
(the fields the evaluation reads, of their types), each frame's owner image a readable int16 array
of its intrinsics' size. A bad part is refused with a FramesFolderError naming the file and what is
wrong, before any frame is scored. ROS-free.
"""
import json
import math
import os
import zipfile

import numpy as np

from .frames import FORMAT_VERSION, FRAMES_INDEX

MAX_INDEX_BYTES = 256 * 1024 * 1024
BOX_NUMBERS = ("x_min", "x_max", "y_min", "y_max")
INTRINSICS = ("width", "height", "fx", "fy", "cx", "cy")


class FramesFolderError(ValueError):
    """A frames folder (or one of its files) refused; str() names the file and the reason."""


def _number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _check_frame(rec, k):
    """The reason frames[k] is not a frame record, or None."""
    if not isinstance(rec, dict):
        return "frames[%d] is not an object" % k
    name = rec.get("name")
    if not isinstance(name, str) or not name or os.sep in name or name.startswith("."):
        return "frames[%d] has no file name (name: %r)" % (k, name)
    intr = rec.get("intrinsics")
    if not isinstance(intr, dict) or not all(_number(intr.get(f)) for f in INTRINSICS):
        return "frame %s: intrinsics need numbers %s" % (name, ", ".join(INTRINSICS))
    if not (intr["width"] >= 1 and intr["height"] >= 1 and intr["fx"] > 0 and intr["fy"] > 0):
        return "frame %s: intrinsics without a size or a focal length" % name
    trees = rec.get("trees")
    if not isinstance(trees, list):
        return "frame %s: trees is not a list" % name
    for b in trees:
        if not isinstance(b, dict) or not isinstance(b.get("tree_id"), int) \
                or not all(_number(b.get(f)) for f in BOX_NUMBERS) or "fully_in_view" not in b:
            return "frame %s: a tree box without tree_id, %s or fully_in_view" % (name, ", ".join(BOX_NUMBERS))
    return None


def _check_index(doc):
    """The reason doc is not a frames index, or None."""
    if not isinstance(doc, dict):
        return "not a JSON object"
    if doc.get("format_version") != FORMAT_VERSION:
        return "format_version %r, this reader knows %d" % (doc.get("format_version"), FORMAT_VERSION)
    if not isinstance(doc.get("config"), dict):
        return "config is not an object"
    trees = doc.get("world_trees")
    if not isinstance(trees, list) or not all(isinstance(t, dict) and isinstance(t.get("id"), int)
                                              and _number(t.get("height")) for t in trees):
        return "world_trees must be a list of trees with an integer id and a height"
    frames = doc.get("frames")
    if not isinstance(frames, list):
        return "frames is not a list"
    for k, rec in enumerate(frames):
        why = _check_frame(rec, k)
        if why:
            return why
    return None


def load_index(folder):
    """frames.json of folder, checked (FramesFolderError naming it otherwise)."""
    path = os.path.join(folder, FRAMES_INDEX)
    try:
        size = os.path.getsize(path)
        if size > MAX_INDEX_BYTES:
            raise FramesFolderError("%s: %d bytes, larger than a frames index holds" % (path, size))
        with open(path, "rb") as f:
            doc = json.loads(f.read().decode("utf-8"))
    except FramesFolderError:
        raise
    except OSError as exc:
        raise FramesFolderError("%s: cannot read it (%s)" % (path, exc.strerror or exc)) from None
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise FramesFolderError("%s: not JSON (%s)" % (path, exc)) from None
    why = _check_index(doc)
    if why:
        raise FramesFolderError("%s: %s" % (path, why))
    return doc


def load_owner(folder, record):
    """(H, W) int16 owner image of the frame ``record`` (a frames.json entry), checked."""
    path = os.path.join(folder, record["name"] + "_owner.npz")
    try:
        with np.load(path, allow_pickle=False) as z:
            owner = z["owner"]
    except OSError as exc:
        raise FramesFolderError("%s: cannot read it (%s)" % (path, exc.strerror or exc)) from None
    except (KeyError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise FramesFolderError("%s: not an .npz with an 'owner' array (%s: %s)"
                                % (path, type(exc).__name__, exc)) from None
    shape = (int(record["intrinsics"]["height"]), int(record["intrinsics"]["width"]))
    if owner.shape != shape or not np.issubdtype(owner.dtype, np.integer):
        raise FramesFolderError("%s: owner is %s %s, the frame's intrinsics say int %dx%d"
                                % (path, owner.dtype, "x".join(map(str, owner.shape)), shape[1], shape[0]))
    return owner


def check_folder(folder):
    """frames.json of folder once it and every frame's cloud and owner image are checked."""
    doc = load_index(folder)
    for rec in doc["frames"]:
        cloud = os.path.join(folder, rec["name"] + ".pcd")
        if not os.path.isfile(cloud):
            raise FramesFolderError("%s: missing (frame %s of %s)" % (cloud, rec["name"],
                                                                      os.path.join(folder, FRAMES_INDEX)))
        load_owner(folder, rec)
    return doc
