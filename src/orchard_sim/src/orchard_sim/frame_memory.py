"""Keep the memory of freed frames for the next frame (glibc's malloc; elsewhere a no-op).

A 1280x720 frame is a dozen arrays of 1-4 MB. glibc serves blocks that large with mmap and
unmaps them when they are freed, so every frame faults its pages in again from the kernel:
on a 2-core VM that was a fifth of the frame time at 1280x720. Raising the mmap and trim
thresholds makes freed frames go back to malloc's heap, where the next frame reuses them.
The images are the same either way; only where their memory comes from changes.
"""
import ctypes
import ctypes.util

M_TRIM_THRESHOLD = -1   # glibc's mallopt parameters (malloc.h)
M_MMAP_THRESHOLD = -3
MMAP_THRESHOLD = 64 << 20    # bytes: blocks below it come from the heap (a 4K RGBA frame is 33 MB)
TRIM_THRESHOLD = 512 << 20   # bytes of free heap top kept before returning memory to the OS

_done = None


def keep_freed_frames():
    """Set malloc's thresholds once per process; True where glibc took them, False elsewhere
    (another C library, or one without mallopt)."""
    global _done
    if _done is not None:
        return _done
    _done = False
    name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(name) if name else None
        mallopt = libc.mallopt if libc is not None else None
    except (OSError, AttributeError):
        mallopt = None
    if mallopt is not None:
        mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
        mallopt.restype = ctypes.c_int
        _done = bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and bool(mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD))
    return _done
