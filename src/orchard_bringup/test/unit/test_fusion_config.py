import os

import pytest
import yaml

from orchard_bringup.fusion.config import ConfigError, FusionConfig, flatten

YAML = os.path.join(os.path.dirname(__file__), "..", "..", "config", "fusion.yaml")


def test_yaml_equals_the_dataclass_defaults():
    with open(YAML) as f:
        doc = yaml.safe_load(f)
    cfg = FusionConfig.from_params(doc, ignore=("node",))
    assert cfg == FusionConfig()
    keys = set(flatten({k: v for k, v in doc.items() if k != "node"}))
    assert keys == set(FusionConfig().as_dict())          # every field is documented in the YAML


def test_unknown_key_and_bad_values_are_named():
    with pytest.raises(ConfigError, match="association_gat"):
        FusionConfig.from_params({"association": {"gat": 1.0}})
    with pytest.raises(ConfigError, match="fused_gate_iou"):
        FusionConfig.from_params({"fused": {"gate_iou": 1.5}})
    with pytest.raises(ConfigError, match="fusion_yolo_height"):
        FusionConfig.from_params({"fusion": {"yolo_height": "laser"}})
    with pytest.raises(ConfigError, match="association_gate.*finite number"):
        FusionConfig.from_params({"association": {"gate": "far"}})
    assert FusionConfig.from_params({"association": {"gate": 1}}).association_gate == 1.0
