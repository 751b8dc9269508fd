"""The mission's watch over its output disk (ROS-free).

The bag is the only output that grows during the flight: it stops at once when the disk under
OUTPUT has less than `min_free_space_mb` left, so the bag is closed whole (its index written) and
mission.json, the map, the fusion's tables and the report still fit. A write that fails for want of
space (another process filled the disk) stops it the same way.
"""
import errno
import os
import time

MB = 1024.0 * 1024.0
# The errors of a write that no retry will mend while the disk stays as it is.
DISK_ERRNOS = {errno.ENOSPC: "no space left on the device", errno.EDQUOT: "disk quota exceeded",
               errno.EFBIG: "file too large for the file system", errno.EROFS: "read-only file system",
               errno.EIO: "input/output error"}


def free_bytes(folder):
    """Bytes an unprivileged writer may still use on the file system of folder."""
    st = os.statvfs(folder)
    return st.f_bavail * st.f_frsize


def disk_fault(exc):
    """The reason a failed write will keep failing (a full, read-only or broken disk), or None when
    the error is of one write alone."""
    if isinstance(exc, OSError) and exc.errno in DISK_ERRNOS:
        return "%s (%s)" % (DISK_ERRNOS[exc.errno], exc)
    return None


class OutputSpace:
    """Says when the free space under folder falls below min_free_mb; the file system is asked at
    most once per period (s, monotonic), so a check per written message costs nothing."""

    def __init__(self, folder, min_free_mb, period=0.5, free=free_bytes, clock=time.monotonic):
        if not min_free_mb >= 0.0:
            raise ValueError("min_free_space_mb must be >= 0, not %r" % (min_free_mb,))
        self.folder = folder
        self.min_free_mb = float(min_free_mb)
        self.period = period
        self._free = free
        self._clock = clock
        self._next = None
        self.last_free_mb = None

    def check(self):
        """None while there is room; otherwise why not (checked at most once per period)."""
        now = self._clock()
        if self._next is not None and now < self._next:
            return None
        self._next = now + self.period
        return self.check_now()

    def check_now(self):
        if self.min_free_mb <= 0.0:
            return None
        try:
            self.last_free_mb = self._free(self.folder) / MB
        except OSError as exc:   # the folder is gone or unreadable: the next write will say more
            return "the free space of %s cannot be read: %s" % (self.folder, exc)
        if self.last_free_mb < self.min_free_mb:
            return "the output disk is full: %.1f MB free under %s, below min_free_space_mb %.1f MB" % (
                self.last_free_mb, self.folder, self.min_free_mb)
        return None
