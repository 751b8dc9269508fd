"""StampBuffer: the depth image of the colour image's own stamp, not the latest one."""
import pytest

from orchard_yolo.stamp_buffer import StampBuffer


def test_nearest_stamp_not_the_latest():
    buf = StampBuffer(4)
    for s in (1.0, 1.333, 1.667, 2.0):
        buf.add(s, "depth@%.3f" % s)
    assert buf.nearest(1.334, 0.1) == ("depth@1.333", pytest.approx(0.001))
    assert buf.nearest(1.0, 0.1)[0] == "depth@1.000"


def test_too_old_or_empty_gives_none():
    buf = StampBuffer(2)
    assert buf.nearest(1.0, 0.1) == (None, None)
    buf.add(1.0, "a")
    buf.add(2.0, "b")
    buf.add(3.0, "c")                       # "a" falls out of the buffer
    item, age = buf.nearest(1.0, 0.1)
    assert item is None and age == pytest.approx(1.0)
    with pytest.raises(ValueError, match="maxlen >= 1"):
        StampBuffer(0)


def test_the_nearest_is_final_once_a_depth_of_the_stamp_or_later_is_in():
    buf = StampBuffer(4)
    assert not buf.has_at_or_after(1.0)
    buf.add(0.933, "previous frame")            # within max_age of 1.0, but the frame's own may come
    assert not buf.has_at_or_after(1.0)
    buf.add(1.0, "own")
    assert buf.has_at_or_after(1.0) and buf.nearest(1.0, 0.1)[0] == "own"
    buf.add(1.067, "next")
    assert buf.has_at_or_after(1.0) and buf.nearest(1.0, 0.1)[0] == "own"
