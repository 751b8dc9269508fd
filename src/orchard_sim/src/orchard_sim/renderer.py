"""Ray-casting renderer of the simulated D435i (Embree through embreex).

One Embree scene per mesh. Primary rays go through pixel centres with optical z = 1, so the ray
parameter of a hit is the depth along the optical axis (what a depth image holds). Shadows are a
second, occlusion-only query from each hit towards the sun.

Per frame: ``render`` gives the true view (colour, depth, who was seen); ``render_depth`` adds
the D435i depth error model on top. The aligned-depth stream is
``apply_depth_noise(render(T_map_color_optical, color_intr).z, ...)``.
"""
from dataclasses import dataclass

import numpy as np
from embreex import rtcore_scene as rtcs
from embreex.mesh_construction import TriangleMesh

from .camera_model import pixel_rays
from .depth_noise import apply_depth_noise
from .shading import Shader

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
    intr: object              # the Intrinsics it was rendered with
    T_map_optical: np.ndarray  # (4, 4) pose it was rendered from


class Renderer:
    def __init__(self, mesh, lighting, shadows=True, seed=0):
        """mesh: mesh.Mesh in map; lighting: lighting.Lighting; shadows: cast sun shadows;
        seed: of the colour sensor noise when ``render`` is given no rng."""
        self.mesh = mesh
        self.shadows = bool(shadows)
        self._scene = rtcs.EmbreeScene()
        self._vertices = np.ascontiguousarray(mesh.vertices, dtype=np.float32)
        TriangleMesh(self._scene, self._vertices, np.ascontiguousarray(mesh.triangles, dtype=np.int32))
        self._tri_owner = np.asarray(mesh.tri_owner, dtype=np.int32)
        self.shader = Shader(mesh, lighting)
        self._rng = np.random.default_rng(seed)
        self._origin_buf = np.zeros((0, 3), dtype=np.float32)

    @property
    def lighting(self):
        return self.shader.lighting

    def set_lighting(self, lighting):
        self.shader.set_lighting(lighting)

    # -- ray queries ---------------------------------------------------------------------------

    def cast(self, origins, dirs):
        """First hits of rays (N, 3) map: (t (N,) float32, inf on miss; tri (N,) int32, -1 on miss).

        t is the ray parameter: hit = origin + t * dir (dir need not be unit).
        """
        origins = np.ascontiguousarray(origins, dtype=np.float32).reshape(-1, 3)
        dirs = np.ascontiguousarray(dirs, dtype=np.float32).reshape(-1, 3)
        if len(origins) == 1 and len(dirs) > 1:
            origins = self._origins(origins[0], len(dirs))
        if len(origins) == 0:
            return np.zeros(0, np.float32), np.zeros(0, np.int32)
        r = self._scene.run(origins, dirs, output=1)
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

    def render(self, T_map_optical, intr, want_color=True, rng=None):
        """The true View from optical frame pose T_map_optical (4x4) with Intrinsics intr."""
        T = np.asarray(T_map_optical, dtype=np.float64)
        R = T[:3, :3].astype(np.float32)
        rays = pixel_rays(intr)
        dirs = rays @ R.T                               # map directions, optical z component 1
        t, tri = self.cast(T[:3, 3][None, :], dirs)
        h, w = intr.height, intr.width
        hit_tri = np.where(tri >= 0, tri, 0)
        owner = np.where(tri >= 0, self._tri_owner[hit_tri], OWNER_SKY).astype(np.int32)
        rgb = None
        if want_color:
            rgb = self.shader.to_uint8(self._colour(T, rays, dirs, t, tri).reshape(h, w, 3),
                                       self._rng if rng is None else rng)
        return View(rgb=rgb, z=t.reshape(h, w), owner=owner.reshape(h, w), tri=tri.reshape(h, w),
                    intr=intr, T_map_optical=T)

    def render_depth(self, T_map_optical, intr, noise_cfg, rng, depth_min, depth_max, want_rgb=True):
        """Noisy D435i depth (H, W) float32 (m, 0 = invalid) and the colour of the same rays
        ((H, W, 3) uint8, for the xyz + rgb cloud; None when want_rgb is False)."""
        view = self.render(T_map_optical, intr, want_color=want_rgb, rng=rng)
        return apply_depth_noise(view.z, noise_cfg, rng, depth_min, depth_max), view.rgb

    def _colour(self, T, rays, dirs, t, tri):
        hit = np.flatnonzero(tri >= 0)
        miss = np.flatnonzero(tri < 0)
        ray_len = np.linalg.norm(rays, axis=1)          # |dir|: optical rays have z = 1
        out = np.empty((len(t), 3), dtype=np.float32)
        if len(miss):
            out[miss] = self.shader.sky(dirs[miss] / ray_len[miss, None])
        if len(hit):
            d = dirs[hit]
            th = t[hit]
            points = T[:3, 3].astype(np.float32) + th[:, None] * d
            unit = d / ray_len[hit, None]
            lit = None
            if self.shadows:
                lit = self._sun_visible(points, tri[hit], unit)
            out[hit] = self.shader.surface(points, tri[hit], unit, th * ray_len[hit], lit)
        return out

    def _sun_visible(self, points, tri, unit):
        n = self.shader.tri_normal[tri]
        # Offset towards the camera's side of the surface, so the ray starts off the triangle.
        side = np.where(np.einsum("ij,ij->i", n, unit) > 0, -1.0, 1.0).astype(np.float32)
        sun = self.shader.sun_dir
        # Surfaces turned away from the sun get no direct light anyway: cast shadow rays only
        # where sunlight could arrive (about half of the hits).
        need = np.flatnonzero((n @ sun) * side > 0)
        origins = points[need] + (side[need] * np.float32(_SHADOW_OFFSET))[:, None] * n[need]
        vis = np.ones(len(points), dtype=np.float32)
        vis[need[self.occluded(origins, sun[None, :])]] = 0.0
        return vis
