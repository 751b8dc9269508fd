"""Which layout a bag is in and what to play from it: the PlaybackPlan.

Two layouts (DESIGN.md, "Contract"):

* ``mission``: bags that mission.launch records: realsense-ros topic names, /tf with
  map -> odom -> base_link -> camera_link and /tf_static with the optical frames;
* ``realsense``: bags recorded with realsense-ros' ``rs_camera.launch`` defaults:
  /camera/color/image_raw (or .../compressed), /camera/depth/image_rect_raw (or
  .../compressedDepth), /camera/aligned_depth_to_color/image_raw, the camera_info topics,
  /camera/depth/color/points only with the pointcloud filter on, frames camera_link,
  camera_color_optical_frame, camera_depth_optical_frame and /tf_static only.

``make_plan(info, options)`` checks that what perception needs is there (the colour image for
YOLO; a point cloud, or a depth image + its camera_info, for PCP), picks raw over compressed,
cloud over depth, decides tf vs a fixed camera pose, and whether the mapper can run; it raises
PlaybackError listing every missing topic at once.
"""
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Set

from ..recording_gate import GATE_TOPIC, GATE_TYPE
from .bag_inspection import TF_STATIC_TOPIC, TF_TOPIC
from .errors import PlaybackError

LAYOUTS = ("auto", "mission", "realsense")
TRISTATE = ("auto", "true", "false")
PCP_INPUTS = ("auto", "cloud", "depth", "aligned")

IMAGE = "sensor_msgs/Image"
COMPRESSED = "sensor_msgs/CompressedImage"
CLOUD = "sensor_msgs/PointCloud2"
CAMERA_INFO = "sensor_msgs/CameraInfo"
TF = "tf2_msgs/TFMessage"
TREES_TOPIC = "/trees/map"                      # the mission's mapped trees (orchard_msgs/TreeArray)
LATCHED_TOPICS = (TREES_TOPIC, "/sim/ground_truth/trees")
FRAME_TRUTH_TOPIC = "/sim/ground_truth/frame"   # the simulator's per-frame truth: playback scores too

PCP, YOLO, MAPPER = "pcp", "yolo", "mapper"


@dataclass
class TopicOverrides:
    """Bag topic names; "" = the realsense-ros name in the camera namespace."""
    color: str = ""
    color_info: str = ""
    depth: str = ""
    depth_info: str = ""
    aligned_depth: str = ""
    points: str = ""

    def resolve(self, camera):
        ns = "/" + camera.strip("/") if camera.strip("/") else ""
        defaults = dict(color=ns + "/color/image_raw", color_info=ns + "/color/camera_info",
                        depth=ns + "/depth/image_rect_raw", depth_info=ns + "/depth/camera_info",
                        aligned_depth=ns + "/aligned_depth_to_color/image_raw",
                        points=ns + "/depth/color/points")
        return {k: (getattr(self, k) or v) for k, v in defaults.items()}


@dataclass
class PlanOptions:
    layout: str = "auto"          # auto | mission | realsense
    camera: str = "camera"        # realsense-ros namespace
    topics: TopicOverrides = field(default_factory=TopicOverrides)
    use_tf: str = "auto"          # auto | true | false
    pcp_input: str = "auto"       # auto | cloud | depth | aligned
    mapping: str = "auto"         # auto | true | false
    map_frame: str = "map"
    camera_frame: str = "camera_link"

    def validate(self):
        for name, value, allowed in (("layout", self.layout, LAYOUTS), ("use_tf", self.use_tf, TRISTATE),
                                     ("pcp_input", self.pcp_input, PCP_INPUTS),
                                     ("mapping", self.mapping, TRISTATE)):
            if value not in allowed:
                raise PlaybackError("parameter %s is %r: expected one of %s" % (name, value, ", ".join(allowed)))
        if not self.map_frame or not self.camera_frame:
            raise PlaybackError("parameters map_frame and camera_frame must not be empty")


@dataclass
class Stream:
    """One image stream: the bag topic played, and the raw topic the detectors read."""
    bag_topic: str
    raw_topic: str
    compressed: bool

    def describe(self):
        return self.bag_topic + (" (decompressed to %s)" % self.raw_topic if self.compressed else "")


@dataclass
class PlaybackPlan:
    layout: str
    color: Stream
    color_info: Optional[str]
    aligned_depth: Optional[Stream]
    pcp_input: str                    # cloud | depth | aligned (the depth aligned to colour)
    pcp_stream: Stream                # the cloud, or the depth image
    depth_info: Optional[str]
    use_tf: bool
    fixed_camera: bool                # publish map -> camera_frame from pitch and height
    mapping: bool
    play_topics: List[str]
    consumers: Dict[str, Set[str]]    # bag topic -> detectors whose output depends on it
    triggers: Dict[str, str]          # bag topic -> detector answering one message of it
    redirects: Dict[str, str] = field(default_factory=dict)   # bag topic -> topic published (renamed or raw)
    gate: bool = False                # the bag has the mission's recording gate: perception uses it
    warnings: List[str] = field(default_factory=list)

    def decode(self):
        """{bag topic: raw topic} of the compressed streams."""
        return {s.bag_topic: s.raw_topic for s in (self.color, self.aligned_depth, self.pcp_stream)
                if s is not None and s.compressed}

    def summary(self):
        return dict(layout=self.layout, color=self.color.describe(), color_info=self.color_info,
                    aligned_depth=self.aligned_depth.describe() if self.aligned_depth else None,
                    pcp_input=self.pcp_input, pcp_topic=self.pcp_stream.describe(), depth_info=self.depth_info,
                    use_tf=self.use_tf, fixed_camera=self.fixed_camera, mapping=self.mapping,
                    play_topics=self.play_topics, redirects=self.redirects, gate=self.gate,
                    warnings=self.warnings)


def _image_stream(info, raw, compressed_suffix, missing, label, out):
    """Stream of raw (preferred) or raw + compressed_suffix, published as out; None (and a note in missing)."""
    for topic, compressed in ((raw, False), (raw + compressed_suffix, True)):
        if not info.has(topic):
            continue
        want = COMPRESSED if compressed else IMAGE
        if info.type_of(topic) != want:
            raise PlaybackError("bag topic %s is a %s, expected %s" % (topic, info.type_of(topic), want))
        return Stream(topic, out, compressed)
    if missing is not None:
        missing.append("%s: %s (or %s)" % (label, raw, raw + compressed_suffix))
    return None


def _check_type(info, topic, want):
    if info.has(topic) and info.type_of(topic) != want:
        raise PlaybackError("bag topic %s is a %s, expected %s" % (topic, info.type_of(topic), want))
    return info.has(topic)


def detect_layout(info, names, map_frame="map"):
    """mission when the bag records /tf reaching the map frame, realsense otherwise."""
    if info.has(TF_TOPIC) and map_frame in {p for p, _ in info.tf_edges | info.static_edges}:
        return "mission"
    return "realsense"


@dataclass
class _Inputs:
    """The bag topics found for perception (make_plan's working state)."""
    color: Optional[Stream]
    color_info: Optional[str]
    aligned: Optional[Stream]
    has_cloud: bool
    depth_info: Optional[str]
    pcp_stream: Optional[Stream] = None
    pcp_input: Optional[str] = None


def _yolo_inputs(info, names, std, missing, warnings):
    """(colour stream, its camera_info topic or None, aligned depth stream or None)."""
    color = _image_stream(info, names["color"], "/compressed", missing, "colour image for YOLO",
                          std["color"])
    color_info = names["color_info"] if _check_type(info, names["color_info"], CAMERA_INFO) else None
    if color is not None and color_info is None:
        warnings.append("no %s in the bag: YOLO detects but gives no heights or positions" % names["color_info"])
    aligned = _image_stream(info, names["aligned_depth"], "/compressedDepth", None, "", std["aligned_depth"])
    if color is not None and aligned is None:
        warnings.append("no %s in the bag: YOLO heights need /trees/map and tf instead" % names["aligned_depth"])
    return color, color_info, aligned


def _choose_pcp_input(inputs, info, options, names, std, missing):
    """Sets inputs.pcp_stream / pcp_input: the cloud when allowed and there, else the depth image +
    its info, else the depth aligned to colour + the colour camera_info (what most realsense-ros
    recordings hold)."""
    if options.pcp_input in ("auto", "cloud") and inputs.has_cloud:
        inputs.pcp_stream, inputs.pcp_input = Stream(names["points"], std["points"], False), "cloud"
        return
    if options.pcp_input == "cloud":
        missing.append("point cloud for PCP (pcp_input cloud): %s" % names["points"])
        return
    depth = _image_stream(info, names["depth"], "/compressedDepth", None, "", std["depth"])
    if options.pcp_input in ("auto", "depth") and depth is not None and inputs.depth_info is not None:
        inputs.pcp_stream, inputs.pcp_input = depth, "depth"
        return
    if options.pcp_input in ("auto", "aligned") and inputs.aligned is not None and inputs.color_info is not None:
        inputs.pcp_stream, inputs.pcp_input = inputs.aligned, "aligned"
        return
    need = [] if depth is not None else ["%s (or %s/compressedDepth)" % (names["depth"], names["depth"])]
    need += [] if inputs.depth_info is not None else [names["depth_info"]]
    aligned_need = ([] if inputs.aligned is not None else [names["aligned_depth"]]) + \
        ([] if inputs.color_info is not None else [names["color_info"]])
    ways = {"depth": [" + ".join(need)], "aligned": [" + ".join(aligned_need)],
            "auto": [" + ".join(need), " + ".join(aligned_need), "a point cloud %s" % names["points"]]}
    missing.append("depth input for PCP: %s" % " or ".join(ways[options.pcp_input]))


def _find_inputs(info, options, names, std, missing, warnings):
    color, color_info, aligned = _yolo_inputs(info, names, std, missing, warnings)
    inputs = _Inputs(color=color, color_info=color_info, aligned=aligned,
                     has_cloud=_check_type(info, names["points"], CLOUD),
                     depth_info=names["depth_info"] if _check_type(info, names["depth_info"], CAMERA_INFO) else None)
    _choose_pcp_input(inputs, info, options, names, std, missing)
    return inputs


def _choose_tf(info, options, layout, missing):
    """Whether the bag's tf places the camera in the map (use_tf); what is missing for that."""
    tf_reaches_camera = info.connected(options.map_frame, options.camera_frame)
    if layout == "mission" and not info.has(TF_TOPIC):
        missing.append("tf of the mission layout: %s (%s -> %s)" % (TF_TOPIC, options.map_frame,
                                                                    options.camera_frame))
    if options.use_tf == "true" and not tf_reaches_camera:
        missing.append("tf from %s to %s (use_tf true): the bag's /tf and /tf_static do not link them"
                       % (options.map_frame, options.camera_frame))
    return tf_reaches_camera if options.use_tf == "auto" else options.use_tf == "true"


def _choose_mapping(info, options, names, has_cloud, use_tf):
    can_map = has_cloud and use_tf
    if options.mapping == "true" and not can_map:
        raise PlaybackError("mapping true needs a point cloud (%s) and tf from %s to %s; the bag has %s"
                            % (names["points"], options.map_frame, options.camera_frame,
                               "neither" if not has_cloud and not use_tf else
                               ("no tf link" if has_cloud else "no point cloud")))
    # A mission bag carries the mission's own /trees/map: mapping again would need a second pass over
    # the bag (the clock going back between passes upsets every tf buffer), and gives the same trees.
    has_map = info.has(TREES_TOPIC)
    return (can_map and not has_map) if options.mapping == "auto" else options.mapping == "true"


def _perception_topics(inputs, mapping):
    """(topics played for the detectors, {topic: detectors that consume it})."""
    color, pcp_stream = inputs.color, inputs.pcp_stream
    play = [color.bag_topic, pcp_stream.bag_topic]
    consumers = {color.bag_topic: {YOLO}, pcp_stream.bag_topic: {PCP} | ({MAPPER} if mapping else set())}
    if inputs.color_info:
        play.append(inputs.color_info)
        consumers[inputs.color_info] = {YOLO}
    if inputs.aligned:
        play.append(inputs.aligned.bag_topic)
        consumers.setdefault(inputs.aligned.bag_topic, set()).add(YOLO)
    if inputs.pcp_input == "depth":
        play.append(inputs.depth_info)
        consumers[inputs.depth_info] = {PCP}
    if inputs.pcp_input == "aligned":   # PCP reads the colour camera's intrinsics too
        consumers[inputs.color_info].add(PCP)
    return play, consumers


def _state_topics(info, options, mapping, use_tf, warnings):
    """(tf, truth, map and gate topics played, whether the recording gate is played)."""
    play = []
    if info.has(TF_STATIC_TOPIC):
        play.append(TF_STATIC_TOPIC)
    for topic in LATCHED_TOPICS:  # recorded once (latched) by the mission; truth only in simulator bags
        if info.has(topic) and not (topic == TREES_TOPIC and mapping):
            play.append(topic)
    if info.has(FRAME_TRUTH_TOPIC):
        play.append(FRAME_TRUTH_TOPIC)
    gate = info.has(GATE_TOPIC)
    if gate and info.type_of(GATE_TOPIC) != GATE_TYPE:
        # Bags of an older mission: a std_msgs/Bool gate, placed in time by its arrival only
        warnings.append("the bag's %s is a %s, not a %s: not played, every frame counts"
                        % (GATE_TOPIC, info.type_of(GATE_TOPIC), GATE_TYPE))
        gate = False
    if gate:
        play.append(GATE_TOPIC)
    if use_tf and info.has(TF_TOPIC):
        play.append(TF_TOPIC)
    elif info.has(TF_TOPIC):
        warnings.append("use_tf false: the bag's /tf is not played; map -> %s is fixed by camera_pitch and "
                        "camera_height" % options.camera_frame)
    return play, gate


def _redirects(inputs, std):
    """{bag topic: published topic} of the renamed and the decompressed topics."""
    redirects = {s.bag_topic: s.raw_topic for s in (inputs.color, inputs.aligned, inputs.pcp_stream) if s is not None}
    for key, topic in (("color_info", inputs.color_info), ("depth_info", inputs.depth_info)):
        if topic:
            redirects[topic] = std[key]
    return {k: v for k, v in redirects.items() if k != v}


def make_plan(info, options):
    """The PlaybackPlan of BagInfo ``info`` for PlanOptions ``options``; PlaybackError if unusable."""
    options.validate()
    names = options.topics.resolve(options.camera)
    std = TopicOverrides().resolve(options.camera)   # what perception.launch subscribes to
    layout = detect_layout(info, names, options.map_frame) if options.layout == "auto" else options.layout
    missing, warnings = [], []
    inputs = _find_inputs(info, options, names, std, missing, warnings)
    use_tf = _choose_tf(info, options, layout, missing)
    if missing:
        raise PlaybackError("bag %s (%s layout) lacks what perception needs:\n    - %s\n  topics in the bag: %s"
                            % (info.path, layout, "\n    - ".join(missing), ", ".join(sorted(info.topics))))
    mapping = _choose_mapping(info, options, names, inputs.has_cloud, use_tf)
    play, consumers = _perception_topics(inputs, mapping)
    state_play, gate = _state_topics(info, options, mapping, use_tf, warnings)
    return PlaybackPlan(layout=layout, color=inputs.color, color_info=inputs.color_info,
                        aligned_depth=inputs.aligned, pcp_input=inputs.pcp_input, pcp_stream=inputs.pcp_stream,
                        depth_info=inputs.depth_info, use_tf=use_tf, fixed_camera=not use_tf, mapping=mapping,
                        play_topics=sorted(set(play + state_play)), consumers=consumers,
                        triggers={inputs.color.bag_topic: YOLO, inputs.pcp_stream.bag_topic: PCP},
                        redirects=_redirects(inputs, std), gate=gate, warnings=warnings)
