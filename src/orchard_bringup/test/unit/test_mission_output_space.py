"""The mission's watch over its output disk: the margin, how often it asks, the errors that mean a
full disk."""
import errno

import pytest

from orchard_bringup.mission.output_space import MB, OutputSpace, disk_fault, free_bytes


def test_below_the_margin_is_a_reason_naming_the_folder_and_the_figures():
    space = OutputSpace("/out", 100.0, free=lambda folder: 40 * MB)
    reason = space.check_now()
    assert reason == "the output disk is full: 40.0 MB free under /out, below min_free_space_mb 100.0 MB"
    assert OutputSpace("/out", 100.0, free=lambda folder: 250 * MB).check_now() is None


def test_zero_means_unwatched_and_a_negative_margin_is_refused():
    assert OutputSpace("/out", 0.0, free=lambda folder: 0).check_now() is None
    with pytest.raises(ValueError, match="min_free_space_mb must be >= 0"):
        OutputSpace("/out", -1.0)


def test_the_file_system_is_asked_at_most_once_per_period():
    asked, now = [], [0.0]
    space = OutputSpace("/out", 10.0, period=0.5, free=lambda folder: asked.append(now[0]) or 5 * MB,
                        clock=lambda: now[0])
    reasons = []
    for k in range(20):           # 20 writes in 1 s
        now[0] = 0.05 * k
        reasons.append(space.check())
    assert asked == [0.0, 0.5]
    assert sum(r is not None for r in reasons) == 2


def test_an_unreadable_folder_is_a_reason():
    def gone(folder):
        raise FileNotFoundError(errno.ENOENT, "No such file or directory", folder)
    assert "cannot be read" in OutputSpace("/out", 10.0, free=gone).check_now()


def test_the_errors_of_a_full_or_broken_disk_are_told_from_the_others():
    assert disk_fault(OSError(errno.ENOSPC, "No space left on device")).startswith("no space left on the device")
    assert disk_fault(OSError(errno.EDQUOT, "Disk quota exceeded")).startswith("disk quota exceeded")
    assert disk_fault(OSError(errno.EINVAL, "Invalid argument")) is None
    assert disk_fault(ValueError("bad message")) is None


def test_free_bytes_reads_the_real_file_system(tmp_path):
    assert free_bytes(str(tmp_path)) > 0
