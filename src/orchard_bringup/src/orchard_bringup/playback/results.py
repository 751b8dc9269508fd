"""The results of a playback: OUTPUT/playback.json, then perception.json (the fusion's save) and
the report, with the node's exit status (ROS-free; the save is a callable of the ROS side)."""
import os

from .camera_pose import camera_attitude
from .cli import EXIT_FAILED
from .frame_log import clear_stale_results, write_json_atomic


def frames_summary(tally):
    """{detector: {given, left_out}} of a frames-answered playback ({} otherwise); tally is the
    Counter of stepping.answered_only."""
    out = {}
    for (detector, kind), n in sorted(tally.items()):
        out.setdefault(detector, dict(given=0, left_out=0))[kind] = n
    return out


def playback_document(cfg, info, plan, frames, wall, frame_log, tally):
    """playback.json: the bag, the plan, the configuration and every detector answer."""
    attitude = None
    if plan.fixed_camera:   # the pose the detections were placed with (camera_pose.camera_attitude)
        pitch, roll, how = camera_attitude(info, cfg.gravity, cfg.camera_pitch)
        attitude = dict(pitch_deg=pitch, roll_deg=roll, height_m=cfg.camera_height, source=how)
    return dict(source="bag", bag=info.summary(), plan=plan.summary(), config=cfg.to_dict(), fixed_camera=attitude,
                mode="step" if cfg.step else "rate", frames_stepped=frames, frames=cfg.frames,
                frames_left_out=frames_summary(tally), wall_time_s=wall, counts=frame_log.counts(),
                missed=frame_log.missed, deterministic=cfg.step and not frame_log.missed,
                digest=frame_log.digest(), detections=frame_log.as_dict())


def write_playback_json(cfg, info, plan, frames, wall, frame_log, tally, log):
    doc = playback_document(cfg, info, plan, frames, wall, frame_log, tally)
    write_json_atomic(os.path.join(cfg.output, "playback.json"), doc)
    log("info", "played %s in %.1f s: %s; deterministic %s" % (info.path, wall, doc["counts"], doc["deterministic"]))


def save_and_report(cfg, save, save_errors, log):
    """save() (/tree_fusion/save; raises one of ``save_errors``), then the report: 0, or EXIT_FAILED
    with the cause logged."""
    try:
        save()
    except save_errors as exc:
        log("error", "%s; %s/playback.json holds the detections" % (exc, cfg.output))
        return EXIT_FAILED
    if not os.path.isfile(os.path.join(cfg.output, "perception.json")):
        log("error", "/tree_fusion/save answered but %s/perception.json does not exist" % cfg.output)
        return EXIT_FAILED
    if not cfg.report:
        return 0
    return write_report_of(cfg.output, log)


def write_report_of(output, log):
    try:
        from orchard_bringup.report import write_report
    except ImportError as exc:
        log("error", "orchard_bringup.report.write_report is not importable (%s): no report written; %s/"
            "perception.json holds the results" % (exc, output))
        return EXIT_FAILED
    try:
        write_report(output)
    except Exception as exc:  # the report's own failure: name it, keep perception.json
        log("error", "write_report(%s) failed: %s: %s" % (output, type(exc).__name__, exc))
        return EXIT_FAILED
    log("info", "report written to %s" % output)
    return 0


def prepare_output(output, log):
    """Creates ``output`` and removes an earlier run's results from it."""
    os.makedirs(output, exist_ok=True)
    stale = clear_stale_results(output)
    if stale:
        log("info", "removed results of an earlier run from %s: %s" % (output, ", ".join(stale)))
