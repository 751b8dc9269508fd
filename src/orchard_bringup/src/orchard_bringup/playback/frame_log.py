"""Every detector answer of a playback, frame by frame, and playback.json (written atomically).

The log is what the determinism test compares: for each method the frames in stamp order, each
with its detections rounded to 0.1 mm / 1e-4 (far below any physical meaning, far above float
noise of a re-run).
"""
import hashlib
import json
import os

from orchard_plumbing import atomic_io

# Files of an earlier run that would look like this run's result if this run fails.
RESULT_FILES = ("playback.json", "perception.json", "report.json", "report.md", "report.html",
                "report_trees.csv", "trees.geojson")


def detection_record(position, height, width, confidence, points, tree_id, box):
    r = lambda v: None if v != v else round(float(v), 4)   # NaN -> None (JSON has no NaN)
    return dict(position=[r(c) for c in position], height=r(height), width=r(width),
                confidence=r(confidence), points=int(points), tree_id=int(tree_id), box=[r(c) for c in box])


def detection_records(detections):
    """detection_record of each orchard_msgs/TreeDetection of an answer."""
    return [detection_record((d.position.x, d.position.y, d.position.z), d.height, d.width, d.confidence,
                             d.point_count, d.tree_id, (d.box_x_min, d.box_y_min, d.box_x_max, d.box_y_max))
            for d in detections]


class FrameLog:
    def __init__(self):
        self.frames = {}          # method -> {stamp: [detection records]}
        self.missed = {}          # method -> [stamps never answered]

    def add(self, method, stamp, detections):
        self.frames.setdefault(method, {})[round(float(stamp), 6)] = list(detections)

    def miss(self, method, stamp):
        self.missed.setdefault(method, []).append(round(float(stamp), 6))

    def counts(self):
        return {m: dict(frames=len(f), detections=sum(len(d) for d in f.values()),
                        missed=len(self.missed.get(m, [])))
                for m, f in sorted(self.frames.items())}

    def as_dict(self):
        return {m: [dict(stamp=s, detections=d) for s, d in sorted(f.items())] for m, f in sorted(self.frames.items())}

    def digest(self):
        """sha256 of the detections: equal for two runs that gave the same detections."""
        return hashlib.sha256(json.dumps(self.as_dict(), sort_keys=True).encode()).hexdigest()


def write_json_atomic(path, doc):
    """JSON with sorted keys, written atomically (NaN kept: a detection's unmeasured height)."""
    atomic_io.write_json(path, doc, sort_keys=True, allow_nan=True)


def clear_stale_results(output):
    """Removes the result files an earlier run left in ``output``; returns their names."""
    removed = []
    for name in RESULT_FILES:
        p = os.path.join(output, name)
        if os.path.isfile(p):
            os.unlink(p)
            removed.append(name)
    return removed
