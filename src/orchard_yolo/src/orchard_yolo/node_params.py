"""The yolo_detector node's private parameters: one table, one default each (config/yolo_detector.yaml
documents the same values; a unit test keeps them equal). The ``detector`` and ``height`` blocks are
parsed by detect.DetectorConfig and height.HeightConfig."""
from dataclasses import dataclass

from orchard_plumbing.params import param

from .cpu_features import RUNTIMES


@dataclass
class YoloNodeParams:
    model: str = param("yolov3-tiny", "yolov3-tiny | yolov3: the network and the published method name")
    weights: str = param("", ".pt, Darknet .weights or .onnx; '' = the package's weights/<model>_orchard.pt")
    runtime: str = param("auto", "inference runtime; auto: the fastest exact one for this CPU", choices=RUNTIMES)
    int8_model: str = param("", "int8 .onnx; '' = quantized at start-up from the weights' NAME.int8.json")
    threads: int = param(2, "CPU threads of the runtime", low=1)
    maxpool_padding: str = param("darknet", "stride-1 maxpool edge: darknet | zeros (a PyTorch-YOLOv3 model)",
                                 choices=("darknet", "zeros"))
    map_frame: str = param("map", "frame of /trees/map when its header has none")
    use_depth: bool = param(True, "subscribe to the aligned depth")
    depth_max_age: float = param(0.1, "s, max stamp difference between a colour image and its depth", low=0.0)
    depth_buffer: int = param(10, "latest aligned depth images kept", low=1)
    depth_wait: float = param(0.3, "s of wall time to wait for the depth of the image's stamp", low=0.0)
    image_queue: int = param(3, "colour images queued while the detector works", low=1)
    tf_timeout: float = param(2.0, "s of wall time, longest wait for the camera <- map transform", low=0.0)
    min_image_side: int = param(32, "px, smaller colour images are ignored", low=1)
    publish_annotated: bool = param(True, "publish yolo/image_annotated")
    log_throttle: float = param(5.0, "s, repeat period of a problem's log", low=0.0, low_open=True)
    model_retry: float = param(30.0, "s, retry loading a model that failed this often", low=0.0, low_open=True)
    gate_topic: str = param("", "orchard_msgs/RecordingGate topic; '' = every frame")
    gate_wait: float = param(0.3, "s of wall time to wait for a gate switch on its way", low=0.0)
    detector: dict = param({}, "detect.DetectorConfig")
    height: dict = param({}, "height.HeightConfig")
