"""The workspace's compiled fast paths (``render/``, liborchard_render.so), loaded with ctypes.

One loader for every module that uses them: the scan converter (``raster.py``) and the depth
noise and point cloud (``depth_noise.py``). catkin puts the library in devel/lib, which
``devel/setup.bash`` adds to LD_LIBRARY_PATH.
"""
import ctypes
import os

import numpy as np

LIBRARY = "liborchard_render.so"

_f32p = np.ctypeslib.ndpointer(np.float32, flags="C_CONTIGUOUS")
_f64p = np.ctypeslib.ndpointer(np.float64, flags="C_CONTIGUOUS")
_i32p = np.ctypeslib.ndpointer(np.int32, flags="C_CONTIGUOUS")
_i16p = np.ctypeslib.ndpointer(np.int16, flags="C_CONTIGUOUS")
_u8p = np.ctypeslib.ndpointer(np.uint8, flags="C_CONTIGUOUS")
_lib = None
_missing = None     # why the library did not load: looked for once, not at every call


class NativeUnavailable(RuntimeError):
    """liborchard_render.so could not be loaded (the workspace is not built)."""


def _library_paths():
    """Where catkin puts the library: LD_LIBRARY_PATH (devel/lib), each CMAKE_PREFIX_PATH's lib."""
    dirs = os.environ.get("LD_LIBRARY_PATH", "").split(os.pathsep)
    dirs += [os.path.join(p, "lib") for p in os.environ.get("CMAKE_PREFIX_PATH", "").split(os.pathsep) if p]
    here = os.path.dirname(os.path.abspath(__file__))
    # A workspace checkout: src/orchard_sim/src/orchard_sim -> devel/lib
    dirs.append(os.path.normpath(os.path.join(here, "..", "..", "..", "..", "devel", "lib")))
    return [os.path.join(d, LIBRARY) for d in dirs if d]


def library():
    """The loaded liborchard_render (ctypes), its functions typed; NativeUnavailable if none."""
    global _lib, _missing
    if _lib is not None:
        return _lib
    if _missing is not None:
        raise NativeUnavailable(_missing)
    tried = []
    for path in _library_paths():
        if not os.path.isfile(path):
            continue
        try:
            lib = ctypes.CDLL(path)
            break
        except OSError as exc:
            tried.append("%s: %s" % (path, exc))
    else:
        _missing = "%s not found (build the workspace: make build)%s" % (
            LIBRARY, "; " + "; ".join(tried) if tried else "")
        raise NativeUnavailable(_missing)
    vp, ci, cf, cd = ctypes.c_void_p, ctypes.c_int, ctypes.c_float, ctypes.c_double
    lib.orr_scene_create.restype = vp
    lib.orr_scene_create.argtypes = [_f32p, ci, _i32p, ci, _f32p, _i32p, cf, ctypes.c_char_p, ci]
    lib.orr_scene_destroy.argtypes = [vp]
    lib.orr_shadow_create.restype = vp
    lib.orr_shadow_create.argtypes = [vp, _f32p, ci, ci]
    lib.orr_shadow_texel.restype = cf
    lib.orr_shadow_texel.argtypes = [vp]
    lib.orr_shadow_destroy.argtypes = [vp]
    lib.orr_render.restype = ci
    lib.orr_render.argtypes = [vp, _f64p, _f64p, _f64p, ci, ci, cd, cd, _f32p, _i32p]
    lib.orr_ids.argtypes = [vp, _i32p, ci, ctypes.c_int32, _i32p, _i32p]
    lib.orr_shade.argtypes = [vp, _f64p, _f64p, _f64p, ci, ci, _f32p, ci, _i16p, vp, cf, ctypes.c_uint32,
                              _f32p, _i32p, _u8p]
    lib.orr_depth_noise.argtypes = [_f32p, ci, ci, _f32p, ctypes.c_uint32, _f32p, _f32p]
    lib.orr_coloured_cloud.argtypes = [_f32p, ci, ci, _f64p, _f64p, _f64p, _f64p, ci, ci, _u8p, _f32p, _u8p, vp]
    lib.orr_isa.restype = ctypes.c_char_p
    _lib = lib
    return lib


def available():
    """Whether the compiled library loads (the NumPy paths stand in where it does not)."""
    try:
        library()
        return True
    except NativeUnavailable:
        return False


def isa():
    """The instruction set its per-pixel loops run on here: 'avx2' or 'baseline'."""
    return library().orr_isa().decode()


