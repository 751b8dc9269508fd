"""Perception health: frames sent while recording vs answers, a silent or vanished method marked
stopped once, with the time of its last answer."""
import pytest

from orchard_bringup.mission.perception_health import PerceptionHealth

METHODS = {"pcp": ("/camera/depth/color/points", "/pcp/detections"),
           "yolo": ("/camera/color/image_raw", "/yolo/detections")}


def health():
    return PerceptionHealth(METHODS, silence_timeout=10.0)


def test_frames_count_only_while_recording_and_answers_match_their_stamps():
    h = health()
    h.on_message("/camera/color/image_raw", 1.0, False, 100.0, 1.0)   # transit: not sent
    h.on_message("/camera/color/image_raw", 2.0, True, 101.0, 2.0)
    h.on_message("/camera/color/image_raw", 2.5, True, 101.5, 2.5)
    h.on_message("/yolo/detections", 2.0, True, 102.0, 3.0)
    h.on_message("/yolo/detections", 9.0, True, 102.1, 3.1)          # a frame it was not sent
    s = h.summary()["yolo"]
    assert (s["frames_sent"], s["frames_answered"], s["last_answer_s"]) == (2, 1, 3.1)
    assert h.check(200.0, 10.0) == [] and not s["stopped"]           # it answered after its last frame


def test_a_silent_method_stops_once_after_the_timeout():
    h = health()
    h.on_message("/camera/depth/color/points", 1.0, True, 100.0, 1.0)
    h.on_message("/pcp/detections", 1.0, True, 100.5, 1.2)             # an answer: it runs
    h.on_message("/camera/depth/color/points", 2.0, True, 101.0, 2.0)   # never answered
    assert h.check(110.9, 12.0) == []
    newly = h.check(111.0, 12.1)
    assert [n for n, _ in newly] == ["pcp"] and "no answer on /pcp/detections for 10 s" in newly[0][1]
    s = h.summary()["pcp"]
    assert s["stopped"] and s["stopped_at_s"] == 1.2 and (s["frames_sent"], s["frames_answered"]) == (2, 1)
    assert h.check(500.0, 50.0) == []                                   # reported once
    assert not h.summary()["yolo"]["stopped"]                           # sent nothing: nothing owed


def test_skipped_frames_before_an_answer_are_no_silence():
    h = health()
    for k in range(5):                                                   # a busy detector skips four
        h.on_message("/camera/color/image_raw", float(k), True, 100.0 + k, float(k))
    h.on_message("/yolo/detections", 4.0, True, 104.5, 4.5)
    assert h.check(1000.0, 100.0) == []                                  # transit after the hover


def test_a_vanished_node_stops_at_once_and_one_that_never_ran_does_not():
    h = health()
    h.on_message("/camera/color/image_raw", 5.0, True, 100.0, 5.0)
    assert h.check(100.0, 5.0, alive={"yolo": False, "pcp": False}) == []   # never seen: perception off
    assert h.check(100.0, 5.0, alive={"yolo": True, "pcp": False}) == []
    newly = h.check(100.1, 5.1, alive={"yolo": False, "pcp": False})
    assert newly == [("yolo", "its node is gone (nothing publishes /yolo/detections)")]
    s = h.summary()
    assert s["yolo"]["stopped_at_s"] == 5.1 and s["yolo"]["ran"]      # never answered: when found
    assert not s["pcp"]["ran"] and not s["pcp"]["stopped"]


def test_bad_timeout_refused():
    with pytest.raises(ValueError, match="perception_silence_timeout"):
        PerceptionHealth(METHODS, silence_timeout=0.0)
