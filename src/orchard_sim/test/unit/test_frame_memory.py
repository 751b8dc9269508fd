"""frame_memory: malloc keeps freed frames where the C library is glibc."""
import platform

import numpy as np

from orchard_sim import frame_memory


def test_glibc_takes_the_thresholds_once():
    first = frame_memory.keep_freed_frames()
    assert first is (platform.libc_ver()[0] == "glibc")
    assert frame_memory.keep_freed_frames() is first


def test_frames_allocate_as_before():
    frame_memory.keep_freed_frames()
    for _ in range(3):
        z = np.full((720, 1280), 2.5, dtype=np.float32)
        assert float(z.sum()) == 2.5 * 720 * 1280
        del z
