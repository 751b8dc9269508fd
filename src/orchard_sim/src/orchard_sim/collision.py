"""Sphere-vs-world collision checks on the analytic primitives of a World (not on the mesh).

Segments are tested as capsules whose radius is interpolated along the frustum at the closest
axis point; ellipsoids conservatively, as the ellipsoid with every radius grown by the sphere
radius; the ground is the plane ``World.ground_z``. A uniform xy grid of cells (each primitive in
every cell its xy bounding box touches) keeps a query to the few primitives near the sphere.
"""
from dataclasses import dataclass
from typing import Optional

import numpy as np

from .world import (MATERIAL_LEAF, OWNER_FOREST, OWNER_GROUND, OWNER_VEGETATION, SEGMENT_NAMES)

_MOTION_CHUNK = 64   # samples of a motion tested together (bounds memory on long motions)


@dataclass
class Contact:
    owner: int                 # tree id >= 0 or world.OWNER_*
    what: str                  # "tree 3 trunk", "tree 3 branch", "tree 3 twig", "tree 3 leaves",
    #                            "vegetation", "forest", "ground"
    distance: float            # penetration depth (m, >= 0; approximate for ellipsoids)
    center: Optional[np.ndarray] = None   # sphere centre where the contact was found (m, map)
    fraction: float = 0.0      # check_motion: where along p0 -> p1 (0..1) the contact was found


def _describe(owner, segment_kind=None, material=None):
    if owner == OWNER_GROUND:
        return "ground"
    if owner == OWNER_FOREST:
        return "forest"
    if owner == OWNER_VEGETATION:
        return "vegetation"
    if segment_kind is not None:
        return "tree %d %s" % (owner, SEGMENT_NAMES.get(int(segment_kind), "wood"))
    return "tree %d %s" % (owner, "leaves" if material == MATERIAL_LEAF else "crown")


class CollisionChecker:
    """Collision queries against one World; build once, query many times."""

    def __init__(self, world, cell_size=1.0):
        if not cell_size > 0:
            raise ValueError("cell_size must be > 0, got %r" % cell_size)
        self.world = world
        self.cell_size = float(cell_size)
        p = world.primitives
        self._p = p
        self._n_seg = p.n_segments
        # Segment constants for the point-to-segment distance.
        self._seg_d = p.seg_p1 - p.seg_p0
        self._seg_dd = np.maximum(np.sum(self._seg_d ** 2, axis=1), 1e-18)
        seg_r = np.maximum(p.seg_r0, p.seg_r1)
        lo = np.concatenate([np.minimum(p.seg_p0, p.seg_p1)[:, :2] - seg_r[:, None],
                             (p.ell_center - p.ell_radii)[:, :2]])
        hi = np.concatenate([np.maximum(p.seg_p0, p.seg_p1)[:, :2] + seg_r[:, None],
                             (p.ell_center + p.ell_radii)[:, :2]])
        self._build_grid(lo, hi)

    def _build_grid(self, lo, hi):
        """CSR grid: cell (ix, iy) holds primitive ids _items[_start[c]:_start[c + 1]], c = ix * ny + iy."""
        n = len(lo)
        if n == 0:
            self._origin = np.zeros(2)
            self._shape = (0, 0)
            self._start = np.zeros(1, dtype=np.int64)
            self._items = np.zeros(0, dtype=np.int64)
            return
        self._origin = lo.min(axis=0)
        cs = self.cell_size
        i0 = np.floor((lo - self._origin) / cs).astype(np.int64)
        i1 = np.floor((hi - self._origin) / cs).astype(np.int64)
        nx, ny = int(i1[:, 0].max()) + 1, int(i1[:, 1].max()) + 1
        self._shape = (nx, ny)
        w = i1[:, 0] - i0[:, 0] + 1
        h = i1[:, 1] - i0[:, 1] + 1
        count = w * h
        prim = np.repeat(np.arange(n), count)
        k = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
        cx = i0[prim, 0] + k % w[prim]
        cy = i0[prim, 1] + k // w[prim]
        cell = cx * ny + cy
        order = np.argsort(cell, kind="stable")
        self._items = prim[order]
        self._start = np.concatenate([[0], np.cumsum(np.bincount(cell, minlength=nx * ny))])

    def _candidates(self, lo, hi):
        """Unique primitive ids whose cells touch the xy box [lo, hi]."""
        nx, ny = self._shape
        if nx == 0:
            return self._items
        i0 = np.floor((np.asarray(lo) - self._origin) / self.cell_size).astype(np.int64)
        i1 = np.floor((np.asarray(hi) - self._origin) / self.cell_size).astype(np.int64)
        x0, y0 = max(i0[0], 0), max(i0[1], 0)
        x1, y1 = min(i1[0], nx - 1), min(i1[1], ny - 1)
        if x0 > x1 or y0 > y1:
            return self._items[:0]
        parts = [self._items[self._start[ix * ny + y0]:self._start[ix * ny + y1 + 1]] for ix in range(x0, x1 + 1)]
        ids = np.concatenate(parts)
        return np.unique(ids) if x1 > x0 or y1 > y0 else ids

    def _penetration(self, centers, radius, ids, ignore_ground):
        """Penetration (S, K) of spheres `centers` (S, 3) into primitives `ids` (K,) and ground (S,)."""
        p = self._p
        seg = ids[ids < self._n_seg]
        ell = ids[ids >= self._n_seg] - self._n_seg
        # Capsule-like frustum: closest axis point, radius interpolated there.
        rel = centers[:, None, :] - p.seg_p0[seg][None, :, :]
        t = np.clip(np.sum(rel * self._seg_d[seg][None], axis=2) / self._seg_dd[seg][None], 0.0, 1.0)
        closest = rel - t[..., None] * self._seg_d[seg][None]
        dist = np.linalg.norm(closest, axis=2)
        r = p.seg_r0[seg][None] + t * (p.seg_r1[seg] - p.seg_r0[seg])[None]
        seg_pen = r + radius - dist
        # Ellipsoid grown by the sphere radius; depth ~ (1 - normalised radius) * smallest grown radius.
        grown = p.ell_radii[ell] + radius
        q = np.sqrt(np.sum(((centers[:, None, :] - p.ell_center[ell][None]) / grown[None]) ** 2, axis=2))
        ell_pen = (1.0 - q) * grown.min(axis=1)[None]
        if ignore_ground:
            ground_pen = np.full(len(centers), -np.inf)
        else:
            ground_pen = self.world.ground_z(centers[:, 0], centers[:, 1]) - (centers[:, 2] - radius)
        return seg, ell, seg_pen, ell_pen, ground_pen

    def _contact(self, seg, ell, seg_pen, ell_pen, ground_pen, center):
        """The deepest contact of one sphere, or None."""
        best, contact = 0.0, None
        if len(seg):
            k = int(np.argmax(seg_pen))
            if seg_pen[k] > best:
                j = seg[k]
                best = float(seg_pen[k])
                owner = int(self._p.seg_owner[j])
                contact = Contact(owner, _describe(owner, segment_kind=self._p.seg_kind[j]), best)
        if len(ell):
            k = int(np.argmax(ell_pen))
            if ell_pen[k] > best:
                j = ell[k]
                best = float(ell_pen[k])
                owner = int(self._p.ell_owner[j])
                contact = Contact(owner, _describe(owner, material=self._p.ell_material[j]), best)
        if ground_pen > best:
            contact = Contact(OWNER_GROUND, "ground", float(ground_pen))
        if contact is not None:
            contact.center = np.array(center, dtype=float)
        return contact

    def check_sphere(self, center, radius, ignore_ground=False) -> Optional[Contact]:
        """The deepest contact of a sphere (m, map) with the world, or None when it is free."""
        c = np.asarray(center, dtype=float).reshape(1, 3)
        ids = self._candidates(c[0, :2] - radius, c[0, :2] + radius)
        seg, ell, sp, ep, gp = self._penetration(c, float(radius), ids, ignore_ground)
        return self._contact(seg, ell, sp[0], ep[0], gp[0], c[0])

    def check_motion(self, p0, p1, radius, step=None, ignore_ground=False) -> Optional[Contact]:
        """First contact of a sphere moving p0 -> p1, sampled every min(step, radius / 2) m.

        Both ends are tested; None when every sample is free.
        """
        p0 = np.asarray(p0, dtype=float)
        p1 = np.asarray(p1, dtype=float)
        radius = float(radius)
        max_step = 0.5 * radius if radius > 0 else 0.01
        step = max_step if step is None else min(float(step), max_step)
        length = float(np.linalg.norm(p1 - p0))
        n = max(2, int(np.ceil(length / step)) + 1) if length > 0 else 1
        fractions = np.linspace(0.0, 1.0, n)
        for a in range(0, n, _MOTION_CHUNK):
            f = fractions[a:a + _MOTION_CHUNK]
            centers = p0[None] + f[:, None] * (p1 - p0)[None]
            ids = self._candidates(centers[:, :2].min(axis=0) - radius, centers[:, :2].max(axis=0) + radius)
            seg, ell, sp, ep, gp = self._penetration(centers, radius, ids, ignore_ground)
            hit = gp > 0
            if len(seg):
                hit |= (sp > 0).any(axis=1)
            if len(ell):
                hit |= (ep > 0).any(axis=1)
            if hit.any():
                s = int(np.argmax(hit))
                contact = self._contact(seg, ell, sp[s], ep[s], gp[s], centers[s])
                contact.fraction = float(f[s])
                return contact
        return None
