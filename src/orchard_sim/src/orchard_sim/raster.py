"""Rasterising renderer of the simulated D435i: the compiled scan converter of ``render/`` (C++).

The same frames as the ray-casting ``renderer.Renderer``: through every pixel centre, the
depth along the optical axis from the hit triangle's plane, the triangle and its owner, and the
colour of ``shading.py`` (ported to C++ beside the scan converter). The mesh is uploaded and
cut into ground-plane chunks once per world; a frame culls the chunks outside its view,
scan-converts the rest and shades each pixel once. Sun shadows come from a depth map of the
scene seen from the sun, built once per world and lighting (the ray caster casts a shadow ray
per lit pixel instead): shadow edges can differ by a texel of that map.

``make_renderer`` picks it, or the ray caster where the library is not built.
"""
import ctypes

import numpy as np

from .depth_noise import apply_depth_noise, noise_reach
from .frame_memory import keep_freed_frames
from .native import NativeUnavailable as RasterUnavailable
from .native import library
from .renderer import OWNER_SKY, View
from .shading import _SRGB_LUT, Shader
from .world import OWNER_GROUND

NEAR = 1.0e-3           # m: closest optical depth seen (the ray caster sees from 0)
CHUNK_SIZE = 2.0        # m: side of the ground-plane cells the mesh is culled by
SHADOW_MAP_SIZE = 4096  # texels per side of the sun's depth map
_SHADOW_OFFSET = 2.0e-3  # m along the normal, as the ray caster's shadow rays start
class RasterRenderer:
    """``renderer.Renderer``'s frames (``render``, ``render_depth``) by scan conversion."""

    backend = "raster"

    def __init__(self, mesh, lighting, shadows=True, seed=0, exposure=0.7):
        """Arguments as ``renderer.Renderer``'s."""
        self._lib = library()
        self.mesh = mesh
        self.shadows = bool(shadows)
        self.shader = Shader(mesh, lighting, exposure=exposure)
        self._rng = np.random.default_rng(seed)
        verts = np.ascontiguousarray(mesh.vertices, dtype=np.float32).reshape(-1, 3)
        tris = np.ascontiguousarray(mesh.triangles, dtype=np.int32).reshape(-1, 3)
        attr = np.ascontiguousarray(self.shader.tri_attr.T, dtype=np.float32)
        owner = np.ascontiguousarray(mesh.tri_owner, dtype=np.int32)
        err = ctypes.create_string_buffer(256)
        self._scene = self._lib.orr_scene_create(verts, len(verts), tris, len(tris), attr, owner,
                                                 CHUNK_SIZE, err, len(err))
        if not self._scene:
            raise ValueError("mesh refused by the rasteriser: %s" % err.value.decode(errors="replace"))
        self._shadow = None
        self._lut = np.ascontiguousarray(_SRGB_LUT, dtype=np.int16)
        self.set_lighting(lighting)

    @property
    def lighting(self):
        return self.shader.lighting

    def set_lighting(self, lighting):
        self.shader.set_lighting(lighting)
        s, light = self.shader, lighting
        glow = 0.0 if light.overcast else 1.0 / max(light.intensity, 1e-6)
        self._light = np.concatenate([s.sun_dir, s.sun_rgb, s.ambient_rgb, s.zenith, s.horizon,
                                      [glow, light.haze, 4095 * s.exposure]]).astype(np.float32)
        if self._shadow:
            self._lib.orr_shadow_destroy(self._shadow)
            self._shadow = None
        if self.shadows:
            self._shadow = self._lib.orr_shadow_create(self._scene, np.ascontiguousarray(s.sun_dir, np.float32),
                                                       SHADOW_MAP_SIZE, OWNER_GROUND)
            # Why at least 1.5 texels off the surface: a lit surface must not shade itself.
            self._shadow_offset = max(_SHADOW_OFFSET, 1.5 * self._lib.orr_shadow_texel(self._shadow))

    def render(self, T_map_optical, intr, want_color=True, rng=None, max_depth=None):
        """The true View from optical frame pose T_map_optical (4x4) with PinholeCamera intr; as
        ``renderer.Renderer.render`` (rng: of the colour sensor noise; max_depth: optical depth
        beyond which nothing is seen, None = unlimited)."""
        T = np.asarray(T_map_optical, dtype=np.float64)
        h, w = intr.height, intr.width
        R = np.ascontiguousarray(T[:3, :3])
        t = np.ascontiguousarray(T[:3, 3])
        K = np.array([intr.fx, intr.fy, intr.cx, intr.cy], dtype=np.float64)
        far = np.inf if max_depth is None else float(max_depth)
        z = np.empty((h, w), dtype=np.float32)
        draw_tri = np.empty((h, w), dtype=np.int32)
        self._lib.orr_render(self._scene, R, t, K, w, h, NEAR, far if np.isfinite(far) else 1e30, z, draw_tri)
        tri = np.empty((h, w), dtype=np.int32)
        owner = np.empty((h, w), dtype=np.int32)
        self._lib.orr_ids(self._scene, draw_tri, h * w, OWNER_SKY, tri, owner)
        rgb = None
        if want_color:
            seed = int((self._rng if rng is None else rng).integers(0, 2 ** 32))
            rgb = np.empty((h, w, 3), dtype=np.uint8)
            self._lib.orr_shade(self._scene, R, t, K, w, h, self._light, int(self.shader.sensor_noise_levels),
                                self._lut, self._shadow, self._shadow_offset if self._shadow else 0.0,
                                seed, z, draw_tri, rgb)
        return View(rgb=rgb, z=z, owner=owner, tri=tri, intr=intr, T_map_optical=T)

    def render_depth(self, T_map_optical, intr, noise_cfg, rng, depth_min, depth_max, want_rgb=True):
        """Noisy D435i depth and the colour of the same pixels, as ``renderer.Renderer.render_depth``."""
        view = self.render(T_map_optical, intr, want_color=want_rgb, rng=rng,
                           max_depth=noise_reach(noise_cfg, depth_max))
        return apply_depth_noise(view.z, noise_cfg, rng, depth_min, depth_max), view.rgb

    def __del__(self):
        lib = getattr(self, "_lib", None)
        if lib is None:
            return
        if getattr(self, "_shadow", None):
            lib.orr_shadow_destroy(self._shadow)
            self._shadow = None
        if getattr(self, "_scene", None):
            lib.orr_scene_destroy(self._scene)
            self._scene = None


BACKENDS = ("auto", "raster", "raycast")


def make_renderer(mesh, lighting, backend="auto", log=None, **kwargs):
    """The renderer of ``backend``: 'raster' (compiled scan converter), 'raycast' (Embree) or
    'auto' (raster where its library loads, else raycast, saying why through ``log``)."""
    from .renderer import Renderer
    if backend not in BACKENDS:
        raise ValueError("renderer backend must be one of %s, not %r" % (", ".join(BACKENDS), backend))
    keep_freed_frames()
    if backend == "raycast":
        return Renderer(mesh, lighting, **kwargs)
    try:
        return RasterRenderer(mesh, lighting, **kwargs)
    except RasterUnavailable as exc:
        if backend == "raster":
            raise
        if log is not None:
            log("rasteriser unavailable (%s): ray casting with Embree instead (slower, same images)" % exc)
        return Renderer(mesh, lighting, **kwargs)
