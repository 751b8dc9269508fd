"""nodes/tree_fusion's own parameters (~node/*; config/fusion.yaml, block `node`, documents the same
defaults); the fusion's are fusion.config.FusionConfig."""
from dataclasses import dataclass

from orchard_plumbing.params import param

SOURCES = ("live", "bag")


@dataclass
class FusionNodeParams:
    use_gate: bool = param(True, "only frames while /mission/recording is true count (false for bags)")
    publish_rate: float = param(1.0, "Hz, /trees/fused", low=0.0, low_open=True, high=50.0)
    tf_timeout: float = param(2.0, "s wall, longest wait for the camera pose at a stamp", low=0.0, high=10.0)
    image_buffer: int = param(15, "latest colour images kept for example frames", low=1, high=300)
    examples_max: int = param(6, "example frames written under OUTPUT/frames/", low=0, high=100)
    example_interval: float = param(5.0, "s, least (sim) time between two examples", low=0.0, high=3600.0)
    log_throttle: float = param(5.0, "s, repeat period of a problem's log line", low=0.0, low_open=True,
                                high=3600.0)
    output: str = param("", "folder of perception.json and frames/")
    source: str = param("live", "written into perception.json", choices=SOURCES)
