"""The mission executive's state machine: ROS-free, driven through ports.

    take off -> scouting with mapping (sec. 4.1-4.2) -> localise trees and rows (sec. 4.3), lane
    pass, localise again -> data-collection waypoints, one per tree, in the snake order they come
    in -> per waypoint: plan (/plan_path, sec. 4.4; retried with other planners and more time, else
    skipped), fly the path (fly_to goals), hover, let the camera settle, record for record_time
    (sec. 5) -> return home, land -> save map and fusion -> mission.json, top view, report.

`ports` is an object with the methods below (nodes/mission gives the ROS ones; the unit tests
plain fakes). Times are sim seconds unless named wall.

    wait_ready()                      raise RuntimeError when a service or server is missing
    world() -> dict                   the world args
    truth() -> [dict]                 true trees {id, row, x, y, height, trunk_diameter, crown_width}
    scout(on_stage) -> ScoutResult    take-off, scouting, localisation, lane pass; on_stage(state name)
    now() -> float; sleep(s)          sim clock
    pose() -> Pose; home() -> Pose    current pose; take-off position
    plan(start, goal, planner, time_limit) -> PlanReply   raise planning.PlannerUnavailable when it is gone
    fly(pose, speed, tolerance, pitch) -> (ok, message)
    camera(on); recording(on, tree_id)
    land() -> (ok, message)
    save_map(path) -> bool
    save_fusion(timeout_wall_s) -> (True | False | None, message)   None: the service is missing
    write_report(output) -> (ok, message)
    close_bag() -> path | None        close the recording (None: nothing recorded)
    perception_check() -> [(method, reason)]   the perception methods that stopped answering now
    perception_summary() -> dict      per method: frames sent while recording, answered, stopped when
    mapping_alive() -> bool | None    whether the mapping node still serves its map (None: cannot say)
    fusion_alive() -> bool | None     whether tree_fusion still offers its save service (None: cannot say)
    recording_halt() -> dict | None   why and when the recording halted for good (a full output disk)
    collisions() -> int; flown() -> m; trail() -> [(x, y, z)]; voxels() -> (N, 3) or None
    stopping() -> bool                shutdown requested (Ctrl-C, node killed)
"""
import math
import os
import time
from dataclasses import dataclass, field
from typing import List

from .geometry import Pose, TreeEstimate, facing_tree, order_tour, simplify_path
from .planning import plan_with_retries
from .record import FAILED, SKIPPED, VISITED, MissionRecord, WaypointLog
from .states import State, StateMachine


class Interrupted(RuntimeError):
    """Shutdown was requested: stop where we are."""


@dataclass
class ScoutResult:
    trees: List[TreeEstimate]
    collection_waypoints: List[Pose]        # ordered lane by lane (orchard_mapping)
    scouting_waypoints: List[Pose] = field(default_factory=list)
    lane_waypoints: List[Pose] = field(default_factory=list)
    scouting_path: list = field(default_factory=list)     # flown (x, y, z)
    lane_path: list = field(default_factory=list)
    scouting_flown_m: float = 0.0
    lane_flown_m: float = 0.0
    altitude: float = 3.5                   # m, scouting altitude (above every crown)
    takeoff_time: float = 0.0               # sim s
    localisation: dict = None               # localisation.json content, when evaluated
    files: dict = field(default_factory=dict)


class MissionExecutive:
    def __init__(self, config, ports, output, log=print):
        self.cfg = config
        self.ports = ports
        self.output = output
        self.log = log
        self.sm = StateMachine(on_change=self._on_state)
        self.record = MissionRecord(output, trail_step=config.trail_step)
        self.scout_result = None
        self.wall_start = time.monotonic()
        self.sim_start = None
        self.landed_at = None
        self.no_planner = False   # the planning service is gone: fly home over the trees
        self.halt_reported = False  # the recording's halt (a full disk) is in the events
        self.record_written = False  # mission.json is on disk as it stands now
        self.fusion_state = None     # None: not seen yet; "running"; "gone" (reported)

    # --- helpers ---------------------------------------------------------------------------
    def _on_state(self, state):
        self.record.states.append(state.value)
        self.log("state %s" % state.value)

    def _go(self, state):
        self._check_stop()
        self.sm.go(state)

    def _check_stop(self):
        if self.ports.stopping():
            raise Interrupted("shutdown requested (Ctrl-C or the node was stopped)")

    def _event(self, text):
        self.record.event(self._now(), text)
        self.log(text)

    def _now(self):
        try:
            return self.ports.now()
        except Exception:
            return None

    def _fly_path(self, path: List[Pose], goal: Pose):
        """fly_to along a planned path, the last goal the exact waypoint. Returns (ok, message)."""
        poses = simplify_path(path, self.cfg.path_simplify_tolerance)
        start = self.ports.pose()
        if poses and math.dist(poses[0].xyz(), start.xyz()) < self.cfg.tolerance:
            poses = poses[1:]
        for p in poses[:-1]:
            self._check_stop()
            ok, message = self.ports.fly(p, self.cfg.speed, self.cfg.tolerance, self.cfg.gimbal_pitch)
            if not ok:
                return False, message
        self._check_stop()
        return self.ports.fly(goal, self.cfg.speed, self.cfg.waypoint_tolerance, self.cfg.gimbal_pitch)

    # --- the mission -----------------------------------------------------------------------
    def run(self):
        """Flies the mission; returns mission.json's content. Never raises for a mission fault:
        the record says where it stopped and why."""
        rec = self.record
        try:
            self.ports.wait_ready()
            rec.world = self.ports.world()
            rec.truth = self.ports.truth()
            self.sim_start = self._now()
            result = self.ports.scout(self._go)
            self.scout_result = result
            rec.localisation = result.localisation
            rec.files.update(result.files)
            rec.set_path("scouting", result.scouting_path, result.scouting_flown_m)
            rec.set_path("lane_pass", result.lane_path, result.lane_flown_m)
            self._collect(result)
            self._return_and_land()
            self._save_and_report()
        except Interrupted as exc:
            self._stop(str(exc), fly_home=False)
        except Exception as exc:  # a fault must still land the drone and leave mission.json
            if self.ports.stopping():   # e.g. rospy.sleep interrupted by the shutdown
                self._stop("shutdown requested (%s: %s)" % (type(exc).__name__, exc), fly_home=False)
            else:
                self._stop("%s: %s" % (type(exc).__name__, exc), fly_home=True)
        finally:
            self._finalise_times()
            try:
                rec.collisions = max(rec.collisions, int(self.ports.collisions()))
            except Exception:
                pass
            self._write_record()
        return rec.to_dict()

    def _collect(self, result):
        rec, cfg = self.record, self.cfg
        waypoints = result.collection_waypoints
        order = order_tour(waypoints, self.ports.pose(), cfg.reverse_if_closer)
        for k, i in enumerate(order):
            tree = facing_tree(waypoints[i], result.trees, cfg.max_range, cfg.hfov_deg)
            rec.waypoints.append(WaypointLog(index=k, tree_id=tree.id if tree else -1, pose=waypoints[i]))
        if not rec.waypoints:
            self._event("no data-collection waypoints: nothing to collect")
            return
        self.log("%d data-collection waypoints" % len(rec.waypoints))
        trail_start = len(self.ports.trail())
        self._collection_trail_start = trail_start
        self._collection_flown_start = self.ports.flown()
        self.ports.camera(cfg.camera_in_transit)
        consecutive_failures = 0
        for wp in rec.waypoints:
            if self.ports.mapping_alive() is False:
                self._mapping_gone(wp)
                return
            self._go(State.PLANNING)
            outcome = plan_with_retries(self.ports.plan, self.ports.pose(), wp.pose, cfg.plan_attempts,
                                        cfg.injected_failures(wp.index), self.ports.stopping)
            self._check_stop()
            rec.add_segment(outcome, wp)
            if outcome.planner_gone:
                self._planner_gone(wp, outcome.reply.message)
                return
            if not outcome.success:
                self._event("waypoint %d (tree %d) skipped: %s" % (wp.index, wp.tree_id, wp.message))
                continue
            if len(outcome.attempts) > 1:
                self._event("waypoint %d planned by %s after %d attempts" % (wp.index, outcome.planner,
                                                                            len(outcome.attempts)))
            self._go(State.FLYING)
            ok, message = self._fly_path(outcome.reply.path, wp.pose)
            if not ok:
                self._check_stop()
                wp.status, wp.message = FAILED, "fly_to aborted: %s" % message
                rec.failed_goals += 1
                consecutive_failures += 1
                self._event("waypoint %d (tree %d) failed: %s" % (wp.index, wp.tree_id, message))
                if consecutive_failures >= cfg.max_consecutive_fly_failures:
                    self._event("%d segments failed in a row: returning home" % consecutive_failures)
                    return
                continue
            consecutive_failures = 0
            self._go(State.HOVERING)
            self._check_perception()   # before the frames: which methods run now
            if not cfg.camera_in_transit:
                self.ports.camera(True)
            self.ports.sleep(cfg.settle_time)
            t0 = self.ports.now()
            self.ports.recording(True, wp.tree_id)
            try:
                self.ports.sleep(cfg.record_time)
            finally:
                self.ports.recording(False, -1)
            wp.hover = [t0, self.ports.now()]
            wp.status = VISITED
            self._check_perception()
            if not cfg.camera_in_transit:
                self.ports.camera(False)

    def _planner_gone(self, wp, message):
        """No planner: the rest of the tour cannot be flown safely; home over the trees, land."""
        rec = self.record
        self.no_planner = True
        rec.stopped_in, rec.reason = State.PLANNING.value, "the planner is gone (%s): the tour stopped at " \
            "waypoint %d; flown home over the trees" % (message, wp.index)
        self._event(rec.reason)
        for later in rec.waypoints[wp.index + 1:]:
            later.status, later.message = SKIPPED, "not tried: the planner is gone"

    def _mapping_gone(self, wp):
        """No mapper: nothing new enters the map the planner flies by; home on its last map, land."""
        rec = self.record
        rec.stopped_in, rec.reason = State.PLANNING.value, "the mapping node is gone: the tour stopped " \
            "before waypoint %d; flown home on the planner's last map" % wp.index
        self._event(rec.reason)
        for later in rec.waypoints[wp.index:]:
            later.status, later.message = SKIPPED, "not tried: the mapping node is gone"

    def _check_perception(self):
        """Says at once when a perception method stops answering, or the recording halted (a full
        output disk); the mission goes on without them."""
        for method, reason in self.ports.perception_check():
            self._event("%s stopped answering: %s; the mission goes on without it" % (method, reason))
        self._check_fusion()
        self._check_recording()

    def _check_fusion(self):
        """tree_fusion gone (once seen running): its live per-tree results are lost; said at once."""
        alive = self.ports.fusion_alive()
        if alive and self.fusion_state is None:
            self.fusion_state = "running"
        elif alive is False and self.fusion_state == "running":
            self.fusion_state = "gone"
            self._event("tree_fusion is gone: the live per-tree results are lost; the mission goes on, and "
                        "playback.launch on mission.bag computes them again")

    def _check_recording(self):
        halt = self.ports.recording_halt()
        if halt is None:
            return
        self.record.recording = halt
        if not self.halt_reported:
            self.halt_reported = True
            self.record.event(halt.get("at_s"), "recording halted: %s; %s; the mission goes on without "
                              "recording" % (halt.get("reason"), halt.get("bag")))
            self.log("recording halted: %s" % halt.get("reason"))

    def _return_and_land(self):
        rec, cfg = self.record, self.cfg
        self._go(State.RETURNING)
        self.ports.camera(False)
        home = self.ports.home()
        here = self.ports.pose()
        goal = Pose(home.x, home.y, cfg.return_altitude, here.yaw)
        ok = False
        outcome = None
        if not self.no_planner:   # without one: straight to the fallback over the trees
            outcome = plan_with_retries(self.ports.plan, here, goal, cfg.plan_attempts, 0, self.ports.stopping)
            rec.add_segment(outcome, None)
        if outcome is None:
            pass
        elif outcome.success:
            ok, message = self._fly_path(outcome.reply.path, goal)
            if not ok:
                rec.failed_goals += 1
                self._event("planned way home failed: %s" % message)
        else:
            self._event("no plan home: %s" % outcome.reply.message)
        if not ok:
            self._fly_home_over_trees()
        self._go(State.LANDING)
        ok, message = self.ports.land()
        self.landed_at = self._now()
        if not ok:
            self._event("landing failed: %s" % message)
        self._collection_done()

    def _fly_home_over_trees(self):
        """Fallback: straight up to the scouting altitude (above every crown), home, (land)."""
        alt = self.scout_result.altitude if self.scout_result else 3.5
        here, home = self.ports.pose(), self.ports.home()
        self._event("flying home over the trees at %.2f m" % alt)
        for p in (Pose(here.x, here.y, alt, here.yaw), Pose(home.x, home.y, alt, here.yaw)):
            ok, message = self.ports.fly(p, self.cfg.speed, self.cfg.tolerance, float("nan"))
            if not ok:
                self.record.failed_goals += 1
                self._event("fly home failed: %s" % message)

    def _collection_done(self):
        start = getattr(self, "_collection_trail_start", None)
        if start is None:
            return
        trail = self.ports.trail()[start:]
        self.record.set_path("collection", trail, self.ports.flown() - self._collection_flown_start)
        self._collection_trail_start = None

    def _save_and_report(self):
        rec = self.record
        self._go(State.SAVING)
        self._close_bag()
        map_file = os.path.join(self.output, "map.bt")
        if self.ports.save_map(map_file):
            rec.files["map"] = map_file
        else:
            self._event("map not saved to %s" % map_file)
        ok, message = self.ports.save_fusion(self.cfg.fusion_timeout)
        rec.fusion = {"saved": bool(ok), "available": ok is not None, "message": message}
        if not ok:
            self._event("tree fusion not saved: %s" % message)
        self._go(State.REPORTING)
        rec.collisions = max(rec.collisions, int(self.ports.collisions()))
        self._check_perception()
        rec.perception = self.ports.perception_summary()
        rec.finished = True
        self._finalise_times()
        self._top_view()
        self._write_record()
        ok, message = self.ports.write_report(self.output)
        rec.report = {"written": bool(ok), "message": message}
        if not ok:
            self._event("report not written: %s" % message)
        self._go(State.DONE)

    def _write_record(self):
        """mission.json now; a write that fails (a full disk) is an event, never the mission's end."""
        try:
            self.record.write()
            self.record_written = True
        except OSError as exc:
            self.record_written = False
            self._event("mission.json not written: %s" % (exc.strerror or exc))

    def _top_view(self):
        from .top_view import mission_top_view
        path = os.path.join(self.output, "mission_top_view.png")
        try:
            voxels = self.ports.voxels()
            mission_top_view(path, self.record, self.scout_result, voxels)
            self.record.files["top_view"] = path
        except Exception as exc:  # a plot must not lose the mission
            self._event("top view not written: %s" % exc)

    def _stop(self, reason, fly_home):
        rec = self.record
        rec.finished = False
        rec.stopped_in = self.sm.state.value
        rec.reason = reason
        self.log("mission stopped in %s: %s" % (rec.stopped_in, reason))
        airborne = self.sm.airborne or self.sm.state is State.TAKEOFF
        try:
            self.sm.go(State.ABORTED)
        except Exception:
            pass
        if fly_home and airborne and not self.ports.stopping():
            try:
                self._fly_home_over_trees()
                ok, message = self.ports.land()
                self._event("landed after the fault" if ok else "landing failed: %s" % message)
            except Exception as exc:
                self._event("return home after the fault failed: %s" % exc)
        try:
            self._collection_done()
        except Exception:
            pass
        try:
            self.record.perception = self.ports.perception_summary()
        except Exception:  # the summary must not hide the fault that stopped the mission
            pass
        self._close_bag()
        try:
            self._check_recording()
        except Exception:
            pass

    def _close_bag(self):
        try:
            bag = self.ports.close_bag()
        except Exception as exc:
            self._event("bag not closed: %s" % exc)
            return
        if bag:
            self.record.files["bag"] = bag

    def _finalise_times(self):
        rec = self.record
        rec.wall_time_s = time.monotonic() - self.wall_start
        node_resources = getattr(self.ports, "node_resources", None)
        if node_resources is not None:
            try:
                rec.cpu_s, rec.peak_rss_mb = node_resources()
            except Exception as exc:  # a figure, never a reason to lose the record
                self._event("CPU and memory per node not measured: %s" % exc)
        now = self._now()
        if now is not None and self.sim_start is not None:
            rec.sim_time_s = now - self.sim_start
            if self.scout_result is not None:
                end = self.landed_at if self.landed_at is not None else now
                rec.flight_time_s = end - self.scout_result.takeoff_time
