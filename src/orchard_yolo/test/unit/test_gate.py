"""The recording gate as a step function of time."""
from orchard_yolo.gate import GateTimeline


def test_state_at_a_stamp_follows_the_last_switch_before_it_whatever_the_arrival_order():
    g = GateTimeline()
    assert not g.known and not g.open_at(5.0)
    g.set(10.0, True)
    g.set(2.0, False)                 # arrives late, belongs earlier
    g.set(12.0, False)
    assert not g.open_at(5.0) and g.open_at(10.0) and g.open_at(11.9) and not g.open_at(12.0)
    assert g.known and g.decided_at(12.0) and not g.decided_at(12.1)


def test_a_disabled_gate_is_always_open():
    g = GateTimeline(enabled=False)
    g.set(1.0, False)
    assert g.open_at(2.0)
