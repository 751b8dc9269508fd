"""The roslaunch command lines that start perception (and the mapper) for a PlaybackPlan.

The bag decides some of perception.launch's arguments (pcp_input cloud, depth or aligned, whether the
mapper runs), so nodes/playback starts these launch files itself, after the inspection: a bag that
cannot be played starts nothing. Only arguments that a launch file declares are passed (roslaunch
refuses undeclared ones), so perception.launch can grow (output, source) without a change here.
"""
import xml.etree.ElementTree as ET

# octomap_server: publish the map after every cloud, stamped with the cloud, so that stepping can
# wait for each insertion (orchard_mapping config/octomap_server.yaml, publish_period).
MAPPING_OVERLAY = "publish_period: 0.0\n"


def declared_args(launch_file):
    """Names of the <arg> elements at the top of a launch file."""
    try:
        root = ET.parse(launch_file).getroot()
    except (OSError, ET.ParseError) as exc:
        raise ValueError("cannot read launch file %s: %s" % (launch_file, exc))
    return {a.get("name") for a in root.findall("arg")}


def perception_args(plan, cfg, declared, yolo_model="", yolo_weights=""):
    """[name:=value] for perception.launch; and the wanted args it does not declare."""
    wanted = dict(camera=cfg.camera.strip("/") or "camera", pcp_input=plan.pcp_input, map_frame=cfg.map_frame,
                  output=cfg.output, source="bag", season=cfg.season,
                  gate=str(bool(getattr(plan, "gate", False))).lower())
    if yolo_model:
        wanted["yolo_model"] = yolo_model
    if yolo_weights:
        wanted["yolo_weights"] = yolo_weights
    if cfg.pcp_overlay:
        wanted["pcp_overlay"] = cfg.pcp_overlay
    if cfg.pcp_trunk_views:
        wanted["pcp_trunk_views"] = "true"
    standard = {"depth": "/%s/depth/image_rect_raw", "aligned": "/%s/aligned_depth_to_color/image_raw"}
    if plan.pcp_input in standard and plan.pcp_stream.raw_topic != standard[plan.pcp_input] % wanted["camera"]:
        wanted["pcp_depth"] = plan.pcp_stream.raw_topic
    args = ["%s:=%s" % (k, v) for k, v in sorted(wanted.items()) if k in declared]
    return args, sorted(k for k in wanted if k not in declared)


def mapping_args(plan, cfg, overlay_file):
    """(octomap_server.launch args, tree_localisation.launch args) for the mapping pass."""
    octo = ["cloud_topic:=%s" % cfg.mapping_points]
    if overlay_file:
        octo.append("overlay:=%s" % overlay_file)
    return octo, []


def launch_commands(plan, cfg, declared, overlay_file=None):
    """([roslaunch command line], undeclared perception.launch args): perception.launch, and with
    mapping octomap_server.launch (``overlay_file``: its parameter overlay) and tree_localisation.launch."""
    args, undeclared = perception_args(plan, cfg, declared, cfg.yolo_model, cfg.yolo_weights)
    commands = [["roslaunch", "orchard_bringup", "perception.launch"] + args]
    if plan.mapping:
        octo, loc = mapping_args(plan, cfg, overlay_file)
        commands.append(["roslaunch", "orchard_mapping", "octomap_server.launch"] + octo)
        commands.append(["roslaunch", "orchard_mapping", "tree_localisation.launch"] + loc)
    return commands, undeclared
