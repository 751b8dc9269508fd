"""PlaybackConfig: the parameters of nodes/playback (config/playback.yaml documents each key)."""
from dataclasses import asdict, dataclass, field, fields

from orchard_plumbing.params import ConfigError, refuse_unknown

from .errors import PlaybackError
from .layout import PlanOptions, TopicOverrides

SEASONS = ("leafy", "leafless")   # orchard_pcp has a config/pcp_SEASON.yaml for each
FRAMES = ("all", "answered")       # every frame | only those the live run answered (step mode)
GRAVITY = ("auto", "imu", "pitch")  # the fixed camera's attitude: the accelerometer's when the bag has one | camera_pitch


@dataclass
class PlaybackConfig:
    bag: str = ""
    output: str = ""
    layout: str = "auto"
    camera: str = "camera"
    topics: TopicOverrides = field(default_factory=TopicOverrides)
    use_tf: str = "auto"
    camera_pitch: float = 0.0       # deg, + = looking down; only without tf
    camera_height: float = 1.2      # m above the map origin; only without tf
    gravity: str = "auto"           # auto | imu | pitch: the fixed camera's pitch and roll from the accelerometer
    pcp_input: str = "auto"
    mapping: str = "auto"
    step: bool = True
    frames: str = "all"
    rate: float = 0.2
    settle: float = 0.05            # s wall
    state_settle: float = 0.2       # s wall, after a /mission/recording switch or a latched topic
    reorder_window: float = 0.5     # s of bag time
    answer_timeout: float = 60.0    # s wall
    max_missed_answers: int = 3
    startup_timeout: float = 120.0  # s wall
    save_timeout: float = 30.0      # s wall
    map_frame: str = "map"
    camera_frame: str = "camera_link"
    mapping_points: str = "/playback/mapping/points"
    verify: bool = True
    report: bool = True
    season: str = "leafy"          # trees in the bag: orchard_pcp's config/pcp_SEASON.yaml
    pcp_overlay: str = ""          # orchard_pcp overlay in place of the season's ('' = the season's)
    pcp_trunk_views: bool = False  # PCP also publishes stems measured alone (trunk diameter, no height)
    yolo_model: str = ""
    yolo_weights: str = ""

    @classmethod
    def from_dict(cls, values):
        """Config from a flat or nested dict (ROS parameters); unknown keys are an error."""
        values = dict(values)
        topics = values.get("topics", None) or {}
        if not isinstance(topics, dict):
            raise PlaybackError("parameter topics must be a mapping, got %r" % (topics,))
        try:
            refuse_unknown([f.name for f in fields(cls)], values)
            refuse_unknown([f.name for f in fields(TopicOverrides)], topics, prefix="topics/")
        except ConfigError as exc:
            raise PlaybackError(str(exc)) from exc
        values.pop("topics", None)
        cfg = cls(topics=TopicOverrides(**{k: str(v) for k, v in topics.items()}))
        for k, v in values.items():
            default = getattr(cfg, k)
            try:
                if isinstance(default, bool):
                    v = _to_bool(k, v)
                elif isinstance(default, int):
                    v = int(v)
                elif isinstance(default, float):
                    v = float(v)
                else:
                    v = str(v).lower() if k in ("layout", "use_tf", "pcp_input", "mapping", "season", "frames",
                                                      "gravity") else str(v)
            except (TypeError, ValueError):
                raise PlaybackError("parameter %s is %r: expected a %s" % (k, v, type(default).__name__))
            setattr(cfg, k, v)
        cfg.validate()
        return cfg

    def validate(self):
        self.plan_options().validate()
        checks = (("camera_pitch", self.camera_pitch, -90.0, 90.0), ("camera_height", self.camera_height, 0.0, 100.0),
                  ("rate", self.rate, 1e-3, 100.0), ("settle", self.settle, 0.0, 10.0),
                  ("state_settle", self.state_settle, 0.0, 10.0),
                  ("reorder_window", self.reorder_window, 0.0, 60.0),
                  ("answer_timeout", self.answer_timeout, 0.1, 3600.0),
                  ("max_missed_answers", self.max_missed_answers, 1, 1000000),
                  ("startup_timeout", self.startup_timeout, 1.0, 3600.0),
                  ("save_timeout", self.save_timeout, 0.1, 3600.0))
        for name, value, lo, hi in checks:
            if not lo <= value <= hi:
                raise PlaybackError("parameter %s = %s is outside [%s, %s]" % (name, value, lo, hi))
        if self.season not in SEASONS:
            raise PlaybackError("parameter season is %r: expected one of %s" % (self.season, ", ".join(SEASONS)))
        if self.gravity not in GRAVITY:
            raise PlaybackError("parameter gravity is %r: expected one of %s" % (self.gravity, ", ".join(GRAVITY)))
        if self.frames not in FRAMES:
            raise PlaybackError("parameter frames is %r: expected one of %s" % (self.frames, ", ".join(FRAMES)))
        if self.frames == "answered" and not self.step:
            raise PlaybackError("frames answered needs step true: rosbag play cannot leave frames out")
        if not self.bag:
            raise PlaybackError("parameter bag is empty: give the bag to play (bag:=FILE)")
        if not self.output:
            raise PlaybackError("parameter output is empty: give the folder for the results (output:=DIR)")

    def plan_options(self):
        return PlanOptions(layout=self.layout, camera=self.camera, topics=self.topics, use_tf=self.use_tf,
                           pcp_input=self.pcp_input, mapping=self.mapping, map_frame=self.map_frame,
                           camera_frame=self.camera_frame)

    def to_dict(self):
        return asdict(self)


def _to_bool(name, v):
    if isinstance(v, bool):
        return v
    if str(v).lower() in ("true", "1", "yes", "on"):
        return True
    if str(v).lower() in ("false", "0", "no", "off"):
        return False
    raise ValueError(name)
