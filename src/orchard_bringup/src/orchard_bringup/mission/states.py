"""The mission's states and the transitions allowed between them.

TAKEOFF -> SCOUTING (sec. 4.1-4.2) -> LOCALISING (sec. 4.3) [-> LANE_PASS -> LOCALISING] ->
PLANNING -> FLYING -> HOVERING (sec. 4.4, 5), per waypoint -> RETURNING -> LANDING -> SAVING ->
REPORTING -> DONE. A fault in the air goes to RETURNING (home and land); one on the ground or a
shutdown ends in ABORTED. mission.json's `stopped_in` names the state the mission stopped in.
"""
from enum import Enum


class State(str, Enum):
    INIT = "INIT"
    TAKEOFF = "TAKEOFF"
    SCOUTING = "SCOUTING"
    LOCALISING = "LOCALISING"
    LANE_PASS = "LANE_PASS"
    PLANNING = "PLANNING"
    FLYING = "FLYING"
    HOVERING = "HOVERING"
    RETURNING = "RETURNING"
    LANDING = "LANDING"
    SAVING = "SAVING"
    REPORTING = "REPORTING"
    DONE = "DONE"
    ABORTED = "ABORTED"


S = State
AIRBORNE = {S.SCOUTING, S.LOCALISING, S.LANE_PASS, S.PLANNING, S.FLYING, S.HOVERING, S.RETURNING}

TRANSITIONS = {
    S.INIT: {S.TAKEOFF},
    S.TAKEOFF: {S.SCOUTING},
    S.SCOUTING: {S.LOCALISING},
    S.LOCALISING: {S.LANE_PASS, S.PLANNING, S.RETURNING},
    S.LANE_PASS: {S.LOCALISING},
    # PLANNING -> PLANNING: the waypoint was skipped, the next one is planned.
    S.PLANNING: {S.FLYING, S.PLANNING, S.RETURNING},
    S.FLYING: {S.HOVERING, S.PLANNING, S.RETURNING},
    S.HOVERING: {S.PLANNING, S.RETURNING},
    S.RETURNING: {S.LANDING},
    S.LANDING: {S.SAVING},
    S.SAVING: {S.REPORTING},
    S.REPORTING: {S.DONE},
    S.DONE: set(),
    S.ABORTED: set(),
}
for _s in list(TRANSITIONS):
    if _s is not S.DONE and _s is not S.ABORTED:
        TRANSITIONS[_s] = TRANSITIONS[_s] | {S.ABORTED}
    if _s in AIRBORNE:
        TRANSITIONS[_s] = TRANSITIONS[_s] | {S.RETURNING}


class TransitionError(RuntimeError):
    pass


class StateMachine:
    """The current state and its history; refuses a transition the table does not allow."""

    def __init__(self, on_change=None):
        self.state = State.INIT
        self.history = [State.INIT]
        self.on_change = on_change

    def go(self, new):
        new = State(new)
        if new is self.state and new is not State.PLANNING:
            return
        if new not in TRANSITIONS[self.state]:
            raise TransitionError("transition %s -> %s is not allowed" % (self.state.value, new.value))
        self.state = new
        self.history.append(new)
        if self.on_change is not None:
            self.on_change(new)

    @property
    def airborne(self):
        return self.state in AIRBORNE
