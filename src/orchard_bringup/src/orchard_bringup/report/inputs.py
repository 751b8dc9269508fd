"""Reading the report's inputs from OUTPUT: mission.json (mission executive), localisation.json and
trees.csv (scout_and_map), perception.json (tree_fusion). Each is optional: a bag played back has no
mission and no truth. A file that exists but cannot be used is an error naming the file and why."""
import csv
import json
import math
import os

INPUT_FILES = ("mission.json", "localisation.json", "perception.json")


class ReportInputError(ValueError):
    """An input of the report is unreadable or malformed; the message names the file."""


def _load_json(path):
    try:
        with open(path, "r", encoding="utf-8") as f:
            data = json.load(f)
    except json.JSONDecodeError as e:
        raise ReportInputError("%s: not valid JSON: %s (line %d, column %d)" % (path, e.msg, e.lineno, e.colno))
    except UnicodeDecodeError as e:
        raise ReportInputError("%s: not UTF-8 text: %s" % (path, e))
    except OSError as e:
        raise ReportInputError("%s: cannot be read: %s" % (path, e.strerror or e))
    if not isinstance(data, dict):
        raise ReportInputError("%s: the top level must be a JSON object, found %s" % (path, type(data).__name__))
    return data


def _expect(data, path, key, kinds, what):
    """data[key] when present must be of one of kinds; absent keys are left to the caller."""
    if key in data and data[key] is not None and not isinstance(data[key], kinds):
        raise ReportInputError("%s: \"%s\" must be %s, found %s" % (path, key, what, type(data[key]).__name__))


def load_inputs(output_dir):
    """{"mission": dict or None, "localisation": ..., "perception": ..., "trees_csv": list or None,
    "missing": [names of absent inputs]}. Raises ReportInputError on a malformed file and
    FileNotFoundError when output_dir itself does not exist."""
    if not os.path.isdir(output_dir):
        raise FileNotFoundError("output folder %s does not exist (or is not a folder)" % output_dir)
    found = {}
    missing = []
    for name in INPUT_FILES:
        path = os.path.join(output_dir, name)
        if os.path.exists(path):
            found[name.split(".")[0]] = _load_json(path)
        else:
            found[name.split(".")[0]] = None
            missing.append(name)
    if found["mission"] is not None:
        p = os.path.join(output_dir, "mission.json")
        for key in ("world", "mission", "paths"):
            _expect(found["mission"], p, key, dict, "an object")
        for key in ("waypoints", "truth"):
            _expect(found["mission"], p, key, list, "a list")
    if found["perception"] is not None:
        p = os.path.join(output_dir, "perception.json")
        for key in ("methods", "height"):
            _expect(found["perception"], p, key, dict, "an object")
        for key in ("trees", "examples"):
            _expect(found["perception"], p, key, list, "a list")
        for name, method in (found["perception"].get("methods") or {}).items():
            if not isinstance(method, dict):
                raise ReportInputError("%s: methods.%s must be an object, found %s"
                                       % (p, name, type(method).__name__))
    playback = os.path.join(output_dir, "playback.json")   # a played bag: how its camera was placed
    found["playback"] = _load_json(playback) if os.path.exists(playback) else None
    if found["playback"] is not None:
        _expect(found["playback"], playback, "fixed_camera", dict, "an object")
    found["trees_csv"] = load_trees_csv(os.path.join(output_dir, "trees.csv"))
    found["missing"] = missing
    return found


def _number(text):
    try:
        value = float(text)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


def _int(text):
    value = _number(text)
    return int(value) if value is not None and value == int(value) else None


def load_trees_csv(path):
    """The trees scout_and_map localised (its trees.csv: id,row,x,y,height,crown_width,truth_...),
    estimated rows only; None when the file is absent. Used for the map when there is no perception."""
    if not os.path.exists(path):
        return None
    try:
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        raise ReportInputError("%s: cannot be read as CSV: %s" % (path, e))
    trees = []
    for r in rows:
        x, y = _number(r.get("x")), _number(r.get("y"))
        if x is None or y is None:
            continue  # a true tree that was missed: it has no estimate
        trees.append({"id": _int(r.get("id")), "row": _int(r.get("row")), "x": x, "y": y,
                      "truth_id": _int(r.get("truth_id")), "truth_x": _number(r.get("truth_x")),
                      "truth_y": _number(r.get("truth_y"))})
    return trees
