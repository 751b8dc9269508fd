"""FusionConfig: every parameter of config/fusion.yaml with its default, validated.

The YAML groups keys (``association: {gate: 0.6}``); here they are flat fields named
``<group>_<key>`` (``association_gate``). ``from_params`` flattens a nested dict (rosparam's
``~`` namespace or the YAML file) and refuses an unknown key or a value out of range, naming it.
"""
from dataclasses import asdict, dataclass

from orchard_plumbing.params import ConfigError, check_choice, check_int, check_range, read_params

YOLO_HEIGHTS = ("paper", "depth")


@dataclass
class FusionConfig:
    map_frame: str = "map"
    # association (beyond the paper): detection -> mapped tree; trees from detections without a map
    association_gate: float = 0.6            # m, map x-y distance to the nearest mapped tree
    association_cluster_radius: float = 0.5  # m, leader clustering of detections without a map
    association_min_views: int = 2           # views a tree built from detections needs
    # per-tree fusion
    fusion_sigma_floor_pcp: float = 0.05     # m, smallest per-view height sigma of PCP (fusion.test: 5 +- 3 cm)
    fusion_sigma_floor_yolo: float = 0.25    # m, of YOLO (its table 2 error: 28 +- 18 cm)
    fusion_outlier_mad_k: float = 3.0        # views beyond k MADs of a method's median are dropped (0: off)
    fusion_yolo_height: str = "paper"        # paper (/yolo/detections) | depth (/yolo/detections_depth)
    # fused detector (the paper's conclusion, sec. 9)
    fused_gate_iou: float = 0.5              # row overlap (1-D IoU) of a cluster's projected box with a YOLO box
    fused_min_confidence: float = 0.1        # YOLO score a gating box needs
    fused_pair_max_dt: float = 0.1           # s, PCP and YOLO frames this close are one frame
    fused_crown_ratio: float = 0.5           # crown width / height assumed when a cluster has none
    # evaluation (sec. 8)
    evaluation_min_visible: float = 0.5      # visible_fraction of a "full tree" (with fully_in_view, in_depth_range)
    evaluation_tp_gate: float = 0.5          # m, cluster stem to true stem for "holds the tree"
    evaluation_tp_min_height_ratio: float = 0.7   # cluster height / true height for "the whole tree"
    evaluation_roi_half_angle_x_deg: float = 25.0  # PCP ROI (orchard_pcp roi/*): a full tree outside is no FN
    evaluation_roi_half_angle_y_deg: float = 29.0
    evaluation_roi_z_min: float = 0.2             # m, PCP ROI nearest depth (orchard_pcp roi/z_min)
    evaluation_roi_boundary_margin: float = 0.05  # m, orchard_pcp checks/boundary_margin (sec. 6)
    evaluation_depth_max: float = 3.0             # m, depth range the tree's axis must lie within (sec. 9)
    evaluation_yolo_min_visible: float = 0.30     # orchard_sim's labelling rule (LABEL_MIN_VISIBLE)
    evaluation_yolo_min_side: float = 0.02        # ... (LABEL_MIN_SIDE, fraction of the image side)
    evaluation_min_seen: int = 2             # frames a tree must be seen in for the height table

    def validate(self):
        def rng(name, lo, hi, lo_open=False):
            check_range(name, getattr(self, name), lo, hi, low_open=lo_open)
        for n in ("association_gate", "association_cluster_radius", "fusion_sigma_floor_pcp",
                  "fusion_sigma_floor_yolo", "evaluation_tp_gate"):
            rng(n, 0.0, 10.0, lo_open=True)
        check_int("association_min_views", self.association_min_views, 1, 1000)
        rng("fusion_outlier_mad_k", 0.0, 100.0)
        rng("fused_gate_iou", 0.0, 1.0)
        rng("fused_min_confidence", 0.0, 1.0)
        rng("fused_pair_max_dt", 0.0, 10.0)
        rng("fused_crown_ratio", 0.0, 10.0, lo_open=True)
        rng("evaluation_min_visible", 0.0, 1.0)
        rng("evaluation_tp_min_height_ratio", 0.0, 1.0)
        rng("evaluation_roi_half_angle_x_deg", 0.0, 89.0, lo_open=True)
        rng("evaluation_roi_half_angle_y_deg", 0.0, 89.0, lo_open=True)
        rng("evaluation_roi_z_min", 0.0, 50.0)
        rng("evaluation_roi_boundary_margin", 0.0, 1.0)
        rng("evaluation_depth_max", 0.0, 100.0, lo_open=True)
        rng("evaluation_yolo_min_visible", 0.0, 1.0)
        rng("evaluation_yolo_min_side", 0.0, 1.0)
        check_int("evaluation_min_seen", self.evaluation_min_seen, 1, 1000)
        check_choice("fusion_yolo_height", self.fusion_yolo_height, YOLO_HEIGHTS)
        if not isinstance(self.map_frame, str) or not self.map_frame:
            raise ConfigError("map_frame", self.map_frame, "a non-empty frame name")
        return self

    @classmethod
    def from_params(cls, params, ignore=()):
        """FusionConfig of a nested dict; keys in ``ignore`` (the node's own blocks) are skipped.
        Unknown keys and wrong types are refused by orchard_plumbing.params.read_params."""
        flat = {k: v for k, v in flatten(params).items() if k not in ignore and k.split("_")[0] not in ignore}
        return read_params(cls, flat).validate()

    def as_dict(self):
        return asdict(self)


def flatten(d, prefix=""):
    out = {}
    for k, v in (d or {}).items():
        key = prefix + str(k)
        if isinstance(v, dict):
            out.update(flatten(v, key + "_"))
        else:
            out[key] = v
    return out
