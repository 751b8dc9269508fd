"""tree_fusion's ~save: OUTPUT/perception.json and the example frames, and the service's answer."""
import os

from . import perception_json
from .examples import write_examples


class ModelInfo:
    """Layers and parameters of each YOLO model named in the run, built once (for perception.json)."""

    def __init__(self):
        self.by_method = {}

    def of(self, methods):
        for m in methods:
            if m in self.by_method:
                continue
            try:
                from orchard_yolo.model import build_model
                s = build_model(m).summary()
                self.by_method[m] = dict(layers=s["layers"], conv_layers=s["conv_layers"], parameters=s["parameters"])
            except Exception as e:    # noqa: BLE001 -- a missing cfg must not stop the save
                self.by_method[m] = dict(layers=None, parameters=None, info_error=str(e))
        return self.by_method


def save_perception(session, lock, output, source, examples, model_info):
    """Writes ``output``/perception.json (and the examples) from ``session``, read under ``lock``;
    (success, message) for std_srvs/Trigger. examples: ExampleFrames; model_info: ModelInfo."""
    if not output:
        return False, "parameter ~node/output is empty: no folder to write perception.json to"
    try:
        with lock:
            kept = examples.kept()
            info = model_info.of(list(session.yolo_methods))
            written = write_examples(output, kept)
            doc = perception_json.build(session, source, info, written)
        path = os.path.join(output, "perception.json")
        perception_json.write_atomic(path, doc)
    except Exception as e:    # noqa: BLE001
        return False, "writing %s failed: %s: %s" % (output, type(e).__name__, e)
    return True, summary_line(path, doc)


def summary_line(path, doc):
    m = doc["methods"]
    return "%s: %d trees; frames pcp %s, yolo %s, fused %s" % (
        path, len(doc["trees"]), m["pcp"].get("frames"), {k: v.get("frames") for k, v in m.items()
                                                          if k.startswith("yolo")}, m["fused"].get("frames"))
