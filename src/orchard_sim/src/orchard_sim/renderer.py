"""Ray-casting renderer of the simulated D435i (Embree through embreex).

One Embree scene per mesh. Primary rays go through pixel centres with optical z = 1, so the ray
parameter of a hit is the depth along the optical axis (what a depth image holds). Shadows are a
second, occlusion-only query from each hit towards the sun.

Per frame: ``render`` gives the true view (colour, depth, who was seen); ``render_depth`` adds
the D435i depth error model on top. The aligned-depth stream is
``apply_depth_noise(render(T_map_color_optical, color_intr).z, ...)``.
"""
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from embreex import rtcore_scene as rtcs
from embreex.mesh_construction import TriangleMesh

from orchard_plumbing.camera import pixel_rays
from .depth_noise import apply_depth_noise, noise_reach
from .shading import A_NORMAL, Shader

OWNER_SKY = -100             # View.owner where the ray hit nothing
_EMBREE_MISS = 1.0e30        # embreex leaves tfar at its initial 1e37 on a miss
_SHADOW_OFFSET = 2.0e-3      # m along the normal: keeps a shadow ray off its own triangle


@dataclass
class View:
    """One rendered frame in one optical frame."""
    rgb: np.ndarray           # (H, W, 3) uint8, or None when colour was not asked for
    z: np.ndarray             # (H, W) float32 true depth along the optical z axis (m), inf on miss
    owner: np.ndarray         # (H, W) int32 tree id / world.OWNER_* of the first hit, OWNER_SKY on miss
    tri: np.ndarray           # (H, W) int32 mesh triangle of the first hit, -1 on miss
    intr: object              # the PinholeCamera it was rendered with
    T_map_optical: np.ndarray  # (4, 4) pose it was rendered from


class Renderer:
    def __init__(self, mesh, lighting, shadows=True, seed=0, exposure=0.7):
        """mesh: mesh.Mesh in map; lighting: lighting.Lighting; shadows: cast sun shadows (one
        more occlusion ray per sunlit pixel); seed: of the colour sensor noise when ``render`` is
        given no rng; exposure: linear gain of the colour camera before sRGB encoding."""
        self.mesh = mesh
        self.shadows = bool(shadows)
        self._scene = rtcs.EmbreeScene()
        self._vertices = np.ascontiguousarray(mesh.vertices, dtype=np.float32)
        TriangleMesh(self._scene, self._vertices, np.ascontiguousarray(mesh.triangles, dtype=np.int32))
        self._tri_owner = np.asarray(mesh.tri_owner, dtype=np.int32)
        self.shader = Shader(mesh, lighting, exposure=exposure)
        self._rng = np.random.default_rng(seed)
        self._origin_buf = np.zeros((0, 3), dtype=np.float32)

    @property
    def lighting(self):
        return self.shader.lighting

    def set_lighting(self, lighting):
        self.shader.set_lighting(lighting)

    # -- ray queries ---------------------------------------------------------------------------

    def cast(self, origins, dirs, t_max=None):
        """First hits of rays (N, 3) map: (t (N,) float32, inf on miss; tri (N,) int32, -1 on miss).

        t is the ray parameter: hit = origin + t * dir (dir need not be unit); hits beyond t_max
        (None = unbounded) count as misses, and Embree skips their geometry (faster).
        """
        origins = np.ascontiguousarray(origins, dtype=np.float32).reshape(-1, 3)
        dirs = np.ascontiguousarray(dirs, dtype=np.float32).reshape(-1, 3)
        if len(origins) == 1 and len(dirs) > 1:
            origins = self._origins(origins[0], len(dirs))
        if len(origins) == 0:
            return np.zeros(0, np.float32), np.zeros(0, np.int32)
        dists = None if t_max is None else np.full(len(origins), t_max, dtype=np.float32)
        r = self._scene.run(origins, dirs, dists=dists, output=1)
        tri = r["primID"].astype(np.int32, copy=False)
        t = r["tfar"]
        t[(tri < 0) | (t > _EMBREE_MISS)] = np.inf
        return t, tri

    def occluded(self, origins, dirs, t_max=None):
        """(N,) bool: does anything lie on each ray within t_max (None = unbounded)?

        dirs may be a single (3,) direction shared by all rays.
        """
        origins = np.ascontiguousarray(origins, dtype=np.float32).reshape(-1, 3)
        dirs = np.ascontiguousarray(dirs, dtype=np.float32).reshape(-1, 3)
        if len(origins) == 0:
            return np.zeros(0, dtype=bool)
        dists = None if t_max is None else np.full(len(origins), t_max, dtype=np.float32)
        return self._scene.run(origins, dirs, dists=dists, query="OCCLUDED") >= 0

    def _origins(self, origin, n):
        # Why a reused buffer: embreex wants one origin per ray; filling beats allocating.
        if len(self._origin_buf) < n:
            self._origin_buf = np.empty((n, 3), dtype=np.float32)
        buf = self._origin_buf[:n]
        buf[:] = origin
        return buf

    # -- frames --------------------------------------------------------------------------------

    def render(self, T_map_optical, intr, want_color=True, rng=None, max_depth=None):
        """The true View from optical frame pose T_map_optical (4x4) with PinholeCamera intr.

        rng: of the colour sensor noise (None: the renderer's own, seeded at construction).
        max_depth: optical depth (m) beyond which nothing is seen (z inf, owner OWNER_SKY, sky
        colour); None = unlimited, as the colour camera needs (the forest behind the trees).
        """
        T = np.asarray(T_map_optical, dtype=np.float64)
        R = T[:3, :3].astype(np.float32)
        dirs_T = R @ _rays_T(intr)                      # (3, N) map directions, optical z = 1
        t, tri = self.cast(T[:3, 3][None, :], np.ascontiguousarray(dirs_T.T), t_max=max_depth)
        h, w = intr.height, intr.width
        owner = np.where(tri >= 0, np.take(self._tri_owner, np.maximum(tri, 0)), OWNER_SKY).astype(np.int32)
        rgb = None
        if want_color:
            col = self._colour(T, intr, dirs_T, t, tri)
            rgb = self.shader.to_uint8(np.ascontiguousarray(col.T).reshape(h, w, 3),
                                       self._rng if rng is None else rng)
        return View(rgb=rgb, z=t.reshape(h, w), owner=owner.reshape(h, w), tri=tri.reshape(h, w),
                    intr=intr, T_map_optical=T)

    def render_depth(self, T_map_optical, intr, noise_cfg, rng, depth_min, depth_max, want_rgb=True):
        """Noisy D435i depth (H, W) float32 (m, 0 = invalid) and the colour of the same rays
        ((H, W, 3) uint8, for the xyz + rgb cloud; None when want_rgb is False).

        Rays stop at ``noise_reach`` (6 sigma beyond depth_max): farther geometry can never come
        back valid, and not tracing it saves about a quarter of the ray cast; the result is the
        same as apply_depth_noise on an unlimited render. The rgb is sky beyond the reach.
        """
        view = self.render(T_map_optical, intr, want_color=want_rgb, rng=rng,
                           max_depth=noise_reach(noise_cfg, depth_max))
        return apply_depth_noise(view.z, noise_cfg, rng, depth_min, depth_max), view.rgb

    def _colour(self, T, intr, dirs, t, tri):
        """(3, N) linear colour of every ray; dirs (3, N), t and tri from cast."""
        hit = tri >= 0
        n_hit = int(np.count_nonzero(hit))
        inv_len = _inverse_ray_length(intr)             # 1 / |dir|: optical rays have z = 1
        if n_hit == 0:
            return self.shader.sky(dirs * inv_len)
        # Why whole arrays when most rays hit: gathering the hits would cost more than shading
        # the few sky pixels for nothing.
        if n_hit > 0.6 * len(t):
            idx, th, tri_h, d, il = None, np.where(hit, t, np.float32(0.0)), np.where(hit, tri, 0), dirs, inv_len
        else:
            idx = np.flatnonzero(hit)
            th, tri_h, d, il = t[idx], tri[idx], dirs[:, idx], inv_len[idx]
        points = T[:3, 3].astype(np.float32)[:, None] + th * d
        a = self.shader.gather(tri_h)
        ndl = self.shader.face(a, d)
        lit = self._sun_visible(points, a[A_NORMAL:A_NORMAL + 3], ndl, hit if idx is None else True) \
            if self.shadows else None
        col = self.shader.surface(points, a, ndl, th / il, lit)
        if idx is not None:
            out = np.empty((3, len(t)), dtype=np.float32)
            out[:, idx] = col
            col = out
        if n_hit < len(t):
            miss = np.flatnonzero(~hit)
            col[:, miss] = self.shader.sky(dirs[:, miss] * inv_len[miss])
        return col

    def _sun_visible(self, points, n, ndl, valid):
        # Surfaces turned away from the sun get no direct light anyway: cast shadow rays only
        # where sunlight could arrive (about half of the hits).
        need = np.flatnonzero((ndl > 0) & valid)
        # Start off the surface on the lit side, so the ray does not hit its own triangle.
        origins = np.take(points, need, axis=1)
        origins += np.float32(_SHADOW_OFFSET) * np.take(n, need, axis=1)
        vis = np.ones(points.shape[1], dtype=np.float32)
        vis[need[self.occluded(np.ascontiguousarray(origins.T), self.shader.sun_dir[None, :])]] = 0.0
        return vis


@lru_cache(maxsize=8)
def _rays_T(intr):
    """pixel_rays(intr) as (3, N) rows, for structure-of-arrays shading."""
    return np.ascontiguousarray(pixel_rays(intr).T)


@lru_cache(maxsize=8)
def _inverse_ray_length(intr):
    """1 / |ray| of pixel_rays(intr): converts optical depth to distance along the ray."""
    rays = pixel_rays(intr)
    return (1.0 / np.linalg.norm(rays.astype(np.float64), axis=1)).astype(np.float32)
