"""Procedural orchard generator: ``generate_world(WorldConfig) -> World``.

Layout (the paper's regular rectangular orchard, section 4): row ``r`` runs along
``along = (cos a, sin a)`` (``a = row_angle``), rows are stacked ``row_spacing`` apart along
``across = (-sin a, cos a)`` (+90 deg), and tree ``j`` of a row sits ``j * tree_spacing`` from the
row start, plus a planting error. Slot (0, 0) is at (origin_x, origin_y).

Each tree is a young central-leader apple tree: a tapering stem (trunk, then leader, all
SEGMENT_TRUNK), scaffold branches from 0.5-0.9 m up the stem to about 3/4 of its height, twigs (the
"minor branches" the paper's labels include, section 5) and, when leafy, leaf clumps at the branch
ends and the top. Its z is then rescaled about its ground so its highest point is exactly its
sampled height, and its truth (height, trunk diameter at 0.3 m, crown width, box) is measured on
the final primitives.

Around the trees: ground vegetation next to some stems (the paper's failure case for Euclidean
clustering, section 9), a few clumps in the lanes, and a background forest band beyond the depth
range (sections 5, 9). With ``ground_clutter`` > 0, what real orchard ground holds besides: a drip
line, clods and grass tufts along the rows, touching every stem of a row.

Randomness: each concern draws from its own stream ``default_rng([seed, STREAM, ...])``, and a
tree's streams are keyed by its planting slot, so changing ``missing``, ``season`` or the vegetation
leaves the other trees exactly as they were.
"""
import math
from dataclasses import dataclass

import numpy as np

from .world import (MATERIAL_BARK, MATERIAL_FOREST_BARK, MATERIAL_FOREST_LEAF, MATERIAL_LEAF,
                    MATERIAL_VEGETATION, OWNER_FOREST, OWNER_VEGETATION, SEGMENT_BRANCH,
                    SEGMENT_TRUNK, SEGMENT_TWIG, Primitives, TreeTruth, World)
from .world_config import WorldConfig

# Random streams, one per concern.
STREAM_LAYOUT = 0
STREAM_WOOD = 1
STREAM_LEAVES = 2
STREAM_VEGETATION = 3
STREAM_FOREST = 4
STREAM_MISSING = 5
STREAM_CLUTTER = 6

TRUNK_MEASURE_HEIGHT = 0.3    # m above the ground where trunk_diameter is measured
STEM_BURY = 0.03              # m the stem starts below the ground, so a slope shows no gap
STEM_TAPER = 0.4              # relative radius lost per metre up the trunk
TIP_RADIUS = 0.004            # m, leader and branch tips
TWIG_RADII = (0.004, 0.002)   # m, twig base and tip
GOLDEN_ANGLE = math.radians(137.5)   # phyllotaxis: successive branches spread around the stem
FOREST_SPACING = 3.0          # m between forest trees, +/- FOREST_JITTER: 2-4 m apart
FOREST_JITTER = 0.5
FOREST_HEIGHT = (5.0, 12.0)   # m
VEGETATION_MIN_HEIGHT = 0.15  # m
CROWN_WIDTH_SAMPLES = 180     # angles sampled on an ellipsoid's equator for the crown width


def stream(seed, *tags):
    """The random generator of one concern (and slot) of a world."""
    return np.random.default_rng([int(seed)] + [int(t) for t in tags])


def row_frame(config):
    """(origin (2,), along (2,), across (2,)) of the planting grid in map xy."""
    a = math.radians(config.row_angle)
    along = np.array([math.cos(a), math.sin(a)])
    across = np.array([-math.sin(a), math.cos(a)])
    return np.array([config.origin_x, config.origin_y], dtype=float), along, across


def planting_position(config, row, slot):
    """Map xy (2,) of a planting slot without the planting error."""
    origin, along, across = row_frame(config)
    return origin + slot * config.tree_spacing * along + row * config.row_spacing * across


def orchard_rectangle_uv(config):
    """(u_min, u_max, v_min, v_max) of the planted rectangle in the row frame, half a spacing of border."""
    return (-0.5 * config.tree_spacing, (config.trees_per_row - 0.5) * config.tree_spacing,
            -0.5 * config.row_spacing, (config.rows - 0.5) * config.row_spacing)


def orchard_corners(config, margin=0.0):
    """(4, 2) map xy of the planted rectangle grown by ``margin``, counter-clockwise."""
    origin, along, across = row_frame(config)
    u0, u1, v0, v1 = orchard_rectangle_uv(config)
    uv = np.array([[u0 - margin, v0 - margin], [u1 + margin, v0 - margin],
                   [u1 + margin, v1 + margin], [u0 - margin, v1 + margin]])
    return origin + uv[:, :1] * along + uv[:, 1:] * across


def ground_slope(config):
    """(slope_x, slope_y) of the ground plane z = slope_x * x + slope_y * y."""
    g = math.tan(math.radians(config.slope_deg))
    az = math.radians(config.slope_azimuth_deg)
    return g * math.cos(az), g * math.sin(az)


# --- geometry buffers ---------------------------------------------------------------------------
@dataclass
class _Parts:
    """Segments and ellipsoids of one piece of the world, as arrays."""
    seg_p0: np.ndarray
    seg_p1: np.ndarray
    seg_r0: np.ndarray
    seg_r1: np.ndarray
    seg_kind: np.ndarray
    ell_center: np.ndarray
    ell_radii: np.ndarray


class _Collector:
    """Accumulates parts with their owner and materials; concatenates once at the end."""

    def __init__(self):
        self.segs = []
        self.ells = []

    def add_segments(self, p0, p1, r0, r1, kind, owner, material):
        n = len(r0)
        if n:
            self.segs.append((p0, p1, r0, r1, np.broadcast_to(kind, (n,)),
                              np.full(n, owner), np.full(n, material)))

    def add_ellipsoids(self, center, radii, owner, material):
        m = len(center)
        if m:
            self.ells.append((center, radii, np.broadcast_to(owner, (m,)), np.full(m, material)))

    def primitives(self):
        prims = Primitives()
        if self.segs:
            cols = list(zip(*self.segs))
            prims.seg_p0, prims.seg_p1 = np.concatenate(cols[0]), np.concatenate(cols[1])
            prims.seg_r0, prims.seg_r1 = np.concatenate(cols[2]), np.concatenate(cols[3])
            prims.seg_kind = np.concatenate(cols[4]).astype(np.int32)
            prims.seg_owner = np.concatenate(cols[5]).astype(np.int32)
            prims.seg_material = np.concatenate(cols[6]).astype(np.int32)
        if self.ells:
            cols = list(zip(*self.ells))
            prims.ell_center, prims.ell_radii = np.concatenate(cols[0]), np.concatenate(cols[1])
            prims.ell_owner = np.concatenate(cols[2]).astype(np.int32)
            prims.ell_material = np.concatenate(cols[3]).astype(np.int32)
        return prims


def _unit(v):
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def _direction(theta, phi):
    """Unit vectors at angle theta from vertical and azimuth phi (radians, arrays)."""
    s = np.sin(theta)
    return np.stack([s * np.cos(phi), s * np.sin(phi), np.cos(theta)], axis=-1)


def _along_polyline(pa, pm, pe, t):
    """Points at fraction t (..., k) along the two-segment branches pa-pm-pe (nb, 3)."""
    first = t < 0.5
    f = np.where(first, t / 0.5, (t - 0.5) / 0.5)[..., None]
    start = np.where(first[..., None], pa[:, None, :], pm[:, None, :])
    end = np.where(first[..., None], pm[:, None, :], pe[:, None, :])
    return start + f * (end - start), _unit(end - start)


def _tilted(direction, rng, angle_lo, angle_hi, up_bias):
    """Random unit vectors at angle_lo..angle_hi (rad) from `direction` (..., 3), biased upwards."""
    w = rng.normal(size=direction.shape)
    perp = _unit(w - np.sum(w * direction, axis=-1, keepdims=True) * direction)
    beta = rng.uniform(angle_lo, angle_hi, size=direction.shape[:-1])[..., None]
    d = direction * np.cos(beta) + perp * np.sin(beta)
    d[..., 2] += up_bias
    return _unit(d)


# --- one orchard tree ---------------------------------------------------------------------------
def _trunk_radius(z, r03):
    """Trunk radius (m) at z above the ground: r03 at 0.3 m, linear taper."""
    return r03 * (1.0 - STEM_TAPER * (z - TRUNK_MEASURE_HEIGHT))


def _grow_wood(config, rng, height):
    """Stem, scaffolds and twigs of one tree, xy relative to its stem, z relative to its ground.

    Returns (parts, trunk radius at 0.3 m, trunk height, anchors for the leaves).
    """
    r03 = 0.5 * rng.uniform(config.trunk_diameter_min, config.trunk_diameter_max)
    z_top = 0.97 * height   # the final rescale puts the highest point exactly at `height`
    hb = min(rng.uniform(0.5, 0.9), 0.45 * height)   # trunk height = first scaffold

    # Stem: the trunk to hb, then a gently wandering leader in three segments.
    n_lead = 3
    lead = np.zeros((n_lead + 1, 3))
    lead[:, 2] = np.linspace(hb, z_top, n_lead + 1)
    lead[1:, :2] = rng.normal(0.0, 0.02, (n_lead, 2))
    lead_r_base = 0.85 * _trunk_radius(hb, r03)
    lead_r = lead_r_base + (TIP_RADIUS - lead_r_base) * np.linspace(0.0, 1.0, n_lead + 1)
    p0 = [np.array([[0.0, 0.0, -STEM_BURY]]), lead[:-1]]
    p1 = [np.array([[0.0, 0.0, hb]]), lead[1:]]
    r0 = [np.array([_trunk_radius(-STEM_BURY, r03)]), lead_r[:-1]]
    r1 = [np.array([_trunk_radius(hb, r03)]), lead_r[1:]]
    kind = [np.full(1 + n_lead, SEGMENT_TRUNK)]

    def leader_radius(z):
        return np.interp(z, lead[:, 2], lead_r)

    # Scaffold branches, lowest at the trunk top, shorter higher up (a spindle shape).
    nb = int(rng.integers(config.branch_count_min, config.branch_count_max + 1))
    i = np.arange(nb)
    zb = hb + (0.72 * z_top - hb) * (i + rng.uniform(0.0, 0.6, nb)) / max(nb, 1)
    attach = np.stack([np.interp(zb, lead[:, 2], lead[:, 0]),
                       np.interp(zb, lead[:, 2], lead[:, 1]), zb], axis=1)
    rel = (zb - hb) / max(z_top - hb, 1e-6)
    phi = rng.uniform(0.0, 2 * math.pi) + i * GOLDEN_ANGLE + rng.normal(0.0, 0.25, nb)
    theta = np.radians(rng.uniform(config.branch_angle_min, config.branch_angle_max, nb))
    # Branch tips curve upwards a little, as on a trained apple tree.
    theta2 = np.clip(theta - np.radians(rng.uniform(-5.0, 20.0, nb)), 0.0, math.radians(100.0))
    phi2 = phi + rng.normal(0.0, 0.15, nb)
    length = rng.uniform(0.75, 1.0, nb) * (0.12 + 0.22 * (1.0 - rel)) * z_top
    rise = 0.5 * (np.cos(theta) + np.cos(theta2))
    length = np.where(rise > 1e-3, np.minimum(length, (0.9 * z_top - zb) / np.maximum(rise, 1e-3)), length)
    d1, d2 = _direction(theta, phi), _direction(theta2, phi2)
    pm = attach + 0.5 * length[:, None] * d1
    pe = pm + 0.5 * length[:, None] * d2
    rb0 = np.minimum(0.55 * leader_radius(zb), 0.02)
    rbm = np.maximum(0.6 * rb0, 0.005)
    p0 += [attach, pm]
    p1 += [pm, pe]
    r0 += [rb0, rbm]
    r1 += [rbm, np.full(nb, TIP_RADIUS)]
    kind.append(np.full(2 * nb, SEGMENT_BRANCH))

    # Twigs: a few per scaffold, and a few on the upper leader.
    k = int(rng.integers(2, 5))
    t = rng.uniform(0.3, 0.95, (nb, k))
    base, bdir = _along_polyline(attach, pm, pe, t)
    twig_dir = _tilted(bdir, rng, math.radians(25.0), math.radians(60.0), 0.3)
    twig_len = rng.uniform(0.08, 0.22, (nb, k))
    n_lt = 3
    lz = rng.uniform(0.75, 0.95, n_lt) * z_top
    lbase = np.stack([np.interp(lz, lead[:, 2], lead[:, 0]), np.interp(lz, lead[:, 2], lead[:, 1]), lz], axis=1)
    ldir = _tilted(np.tile([0.0, 0.0, 1.0], (n_lt, 1)), rng, math.radians(30.0), math.radians(60.0), 0.0)
    llen = rng.uniform(0.08, 0.2, n_lt)
    twig_p0 = np.concatenate([base.reshape(-1, 3), lbase])
    twig_p1 = np.concatenate([(base + twig_len[..., None] * twig_dir).reshape(-1, 3), lbase + llen[:, None] * ldir])
    nt = len(twig_p0)
    p0.append(twig_p0)
    p1.append(twig_p1)
    r0.append(np.full(nt, TWIG_RADII[0]))
    r1.append(np.full(nt, TWIG_RADII[1]))
    kind.append(np.full(nt, SEGMENT_TWIG))

    parts = _Parts(np.concatenate(p0), np.concatenate(p1), np.concatenate(r0), np.concatenate(r1),
                   np.concatenate(kind).astype(np.int32), np.zeros((0, 3)), np.zeros((0, 3)))
    anchors = dict(branches=(attach, pm, pe), leader=lead, twig_tips=twig_p1)
    return parts, r03, hb, anchors


def _grow_leaves(config, rng, anchors):
    """Leaf clump ellipsoids (centres, radii) around branch ends, twig tips and the leader top."""
    density = config.leaf_density
    if density <= 0.0:
        return np.zeros((0, 3)), np.zeros((0, 3))
    rc = 0.06 + 0.16 * density                   # m, typical clump radius
    per_branch = int(round(1 + 2.5 * density))   # clumps per scaffold
    attach, pm, pe = anchors["branches"]
    lead = anchors["leader"]
    centres, sizes = [], []
    if len(attach):
        t = rng.uniform(0.5, 1.0, (len(attach), per_branch))
        pts, _ = _along_polyline(attach, pm, pe, t)
        pts = pts.reshape(-1, 3)
        centres.append(pts + rng.normal(0.0, 0.3 * rc, pts.shape))
        sizes.append(np.full(len(pts), rc))
    # Upper leader: a crown top clump and a few along it.
    tip = lead[-1]
    centres.append(tip[None, :] - [0.0, 0.0, 0.2 * rc])
    sizes.append([1.2 * rc])
    z = rng.uniform(0.55, 0.9, per_branch) * tip[2]
    along = np.stack([np.interp(z, lead[:, 2], lead[:, 0]), np.interp(z, lead[:, 2], lead[:, 1]), z], axis=1)
    along[:, :2] += rng.normal(0.0, 0.6 * rc, (per_branch, 2))
    centres.append(along)
    sizes.append(np.full(per_branch, rc))
    # Some twig tips carry a small clump.
    tips = anchors["twig_tips"]
    tips = tips[rng.uniform(size=len(tips)) < 0.4 * density]
    centres.append(tips)
    sizes.append(np.full(len(tips), 0.6 * rc))
    centres = np.concatenate(centres)
    size = np.concatenate([np.asarray(s, dtype=float) for s in sizes])
    size = size * rng.uniform(0.75, 1.25, len(size))
    shape = np.stack([rng.uniform(0.8, 1.2, len(size)), rng.uniform(0.8, 1.2, len(size)),
                      rng.uniform(0.6, 0.9, len(size))], axis=1)
    return centres, size[:, None] * shape


def _height_scale(parts, height):
    """Factor s on z (about the ground) that puts the highest point of `parts` exactly at `height`.

    The top of a segment end is s * z + r (radii do not scale), of an ellipsoid s * (cz + rz); the
    highest point is the max of these lines in s, so the exact s is the smallest (height - b) / a.
    """
    a = np.concatenate([parts.seg_p0[:, 2], parts.seg_p1[:, 2], parts.ell_center[:, 2] + parts.ell_radii[:, 2]])
    b = np.concatenate([parts.seg_r0, parts.seg_r1, np.zeros(len(parts.ell_center))])
    up = a > 1e-9
    return float(np.min((height - b[up]) / a[up]))


def _grow_tree(config, row, slot, height):
    """Parts of one orchard tree: stem at the xy origin, z from its ground, top exactly at `height`."""
    parts, r03, hb, anchors = _grow_wood(config, stream(config.seed, STREAM_WOOD, row, slot), height)
    if config.leafy:
        parts.ell_center, parts.ell_radii = _grow_leaves(
            config, stream(config.seed, STREAM_LEAVES, row, slot), anchors)
    s = _height_scale(parts, height)
    for arr in (parts.seg_p0, parts.seg_p1, parts.ell_center, parts.ell_radii):
        arr[:, 2] *= s
    # The trunk keeps its sampled diameter at 0.3 m after the rescale: recompute its taper.
    parts.seg_r0[0] = _trunk_radius(parts.seg_p0[0, 2], r03)
    parts.seg_r1[0] = _trunk_radius(parts.seg_p1[0, 2], r03)
    return parts


def indices_by_owner(owners, wanted):
    """{owner: the indices of its entries in `owners`, in their order} for each of `wanted`: one
    sort for all, where a mask per owner would scan every primitive once per tree."""
    order = np.argsort(owners, kind="stable")
    ranked = owners[order]
    lo = np.searchsorted(ranked, wanted, "left")
    hi = np.searchsorted(ranked, wanted, "right")
    return {int(w): order[a:b] for w, a, b in zip(wanted, lo, hi)}


def tree_truth_from_geometry(prims, owner, x, y, z_ground, seg_index=None, ell_index=None):
    """Height, trunk diameter, crown width and box (TreeTruth fields) of `owner`'s primitives.
    seg_index / ell_index: indices_by_owner of the segments / ellipsoids (else found here).

    Segments count as capsules (the collision model), ellipsoids exactly.
    """
    s = seg_index[owner] if seg_index is not None else np.nonzero(prims.seg_owner == owner)[0]
    e = ell_index[owner] if ell_index is not None else np.nonzero(prims.ell_owner == owner)[0]
    p0, p1, r0, r1 = prims.seg_p0[s], prims.seg_p1[s], prims.seg_r0[s], prims.seg_r1[s]
    c, rad = prims.ell_center[e], prims.ell_radii[e]
    lo = np.min(np.concatenate([p0 - r0[:, None], p1 - r1[:, None], c - rad]), axis=0)
    hi = np.max(np.concatenate([p0 + r0[:, None], p1 + r1[:, None], c + rad]), axis=0)

    # Trunk diameter: the stem segment that spans 0.3 m, interpolated along its frustum.
    zq = z_ground + TRUNK_MEASURE_HEIGHT
    stem = prims.seg_kind[s] == SEGMENT_TRUNK
    z0, z1 = p0[stem, 2], p1[stem, 2]
    spans = np.nonzero((np.minimum(z0, z1) <= zq) & (zq <= np.maximum(z0, z1)))[0]
    trunk_diameter = float("nan")
    if len(spans):
        j = spans[0]
        f = (zq - z0[j]) / (z1[j] - z0[j]) if z1[j] != z0[j] else 0.0
        trunk_diameter = float(2.0 * (r0[stem][j] + f * (r1[stem][j] - r0[stem][j])))

    # Crown width: twice the widest horizontal reach from the stem axis.
    axis = np.array([x, y])
    reach = [np.linalg.norm(p0[:, :2] - axis, axis=1) + r0, np.linalg.norm(p1[:, :2] - axis, axis=1) + r1]
    if len(c):
        ang = np.linspace(0.0, 2 * math.pi, CROWN_WIDTH_SAMPLES, endpoint=False)
        ex = c[:, :1] + rad[:, :1] * np.cos(ang) - x
        ey = c[:, 1:2] + rad[:, 1:2] * np.sin(ang) - y
        reach.append(np.max(np.hypot(ex, ey), axis=1))
    crown_width = float(2.0 * np.max(np.concatenate(reach)))
    return dict(height=float(hi[2] - z_ground), trunk_diameter=trunk_diameter,
                crown_width=crown_width, bbox_min=lo, bbox_max=hi)


# --- world --------------------------------------------------------------------------------------
def _layout(config):
    """[(row, slot, x, y)] of the planted trees, row by row, with planting errors."""
    rng = stream(config.seed, STREAM_LAYOUT)
    n = config.n_slots
    pick = stream(config.seed, STREAM_MISSING)   # its own stream: `missing` moves no other tree
    empty = set(pick.choice(n, size=config.missing, replace=False).tolist()) if config.missing else set()
    jitter = rng.normal(0.0, config.position_jitter, (n, 2)) if config.position_jitter > 0 else np.zeros((n, 2))
    # Heights come from the layout stream too, per slot, so one slot keeps its height.
    heights = rng.uniform(config.height_min, config.height_max, n)
    out = []
    for k in range(n):
        if k in empty:
            continue
        row, slot = divmod(k, config.trees_per_row)
        xy = planting_position(config, row, slot) + jitter[k]
        out.append((row, slot, float(xy[0]), float(xy[1]), float(heights[k])))
    return out


def _ground(config, xy):
    sx, sy = ground_slope(config)
    return sx * xy[..., 0] + sy * xy[..., 1]


def _ellipsoid_on_ground(config, xy, height):
    """Centres and z radii of clumps of total `height` sitting (slightly sunk) on the ground."""
    rz = height / 1.8
    return np.column_stack([xy, _ground(config, xy) + 0.8 * rz]), rz


def _vegetation(config, trees, collector):
    """Clumps 0.15-0.4 m from a fraction of the stems, and a few in the lanes."""
    rng = stream(config.seed, STREAM_VEGETATION)
    hmax = config.vegetation_height_max
    n_near = int(round(config.vegetation_fraction * len(trees)))
    if n_near:
        chosen = rng.choice(len(trees), size=n_near, replace=False)
        per_stem = rng.integers(1, 4, n_near)
        stems = np.array([[trees[i].x, trees[i].y] for i in chosen]).repeat(per_stem, axis=0)
        m = len(stems)
        ang = rng.uniform(0.0, 2 * math.pi, m)
        dist = rng.uniform(0.15, 0.4, m)
        xy = stems + dist[:, None] * np.column_stack([np.cos(ang), np.sin(ang)])
        h = rng.uniform(VEGETATION_MIN_HEIGHT, hmax, m)
        centre, rz = _ellipsoid_on_ground(config, xy, h)
        radii = np.column_stack([rng.uniform(0.1, 0.25, m), rng.uniform(0.1, 0.25, m), rz])
        collector.add_ellipsoids(centre, radii, OWNER_VEGETATION, MATERIAL_VEGETATION)
    # Lanes, the outer ones included, within the length of the rows (the take-off spot stays clear).
    n_lane = int(round(0.8 * config.vegetation_fraction * (config.rows + 1) * config.trees_per_row))
    if n_lane:
        origin, along, across = row_frame(config)
        lane = rng.integers(0, config.rows + 1, n_lane)
        v = (lane - 0.5 + rng.uniform(-0.3, 0.3, n_lane)) * config.row_spacing
        u = rng.uniform(0.0, (config.trees_per_row - 1) * config.tree_spacing, n_lane)
        xy = origin + u[:, None] * along + v[:, None] * across
        h = rng.uniform(VEGETATION_MIN_HEIGHT, hmax, n_lane)
        centre, rz = _ellipsoid_on_ground(config, xy, h)
        radii = np.column_stack([rng.uniform(0.1, 0.3, n_lane), rng.uniform(0.1, 0.3, n_lane), rz])
        collector.add_ellipsoids(centre, radii, OWNER_VEGETATION, MATERIAL_VEGETATION)


def _ground_clutter(config, collector):
    """Under each row, what real orchard ground holds that RANSAC's plane keeps: a drip line (a
    2 cm hose on the ground 0.1-0.2 m beside the stems), clods (3-8 cm) and tufts of grass (5-15 cm
    high) within 0.5 m of the row line, touching the stems; their number scales with
    ``ground_clutter``. The trees still stand on the ground plane (their truth is unchanged)."""
    level = config.ground_clutter
    if level <= 0.0:
        return
    rng = stream(config.seed, STREAM_CLUTTER)
    origin, along, across = row_frame(config)
    length = (config.trees_per_row - 1) * config.tree_spacing
    span = length + 1.2                              # 0.6 m beyond the end trees
    hose_r = 0.01
    u = np.arange(-0.6, length + 0.6 + 1e-9, 0.25)
    for row in range(config.rows):
        v0 = row * config.row_spacing
        # The drip line, in pieces that wander a little.
        side = rng.choice([-1.0, 1.0]) * rng.uniform(0.1, 0.2)
        p = origin + u[:, None] * along + (v0 + side + rng.uniform(-0.03, 0.03, len(u)))[:, None] * across
        pts = np.column_stack([p, _ground(config, p) + hose_r])
        n = len(pts) - 1
        collector.add_segments(pts[:-1], pts[1:], np.full(n, hose_r), np.full(n, hose_r), SEGMENT_TWIG,
                               OWNER_VEGETATION, MATERIAL_FOREST_BARK)
        # Clods, half sunk.
        m = int(round(level * 8 * span))
        xy = origin + rng.uniform(-0.6, length + 0.6, m)[:, None] * along + \
            (v0 + rng.uniform(-0.5, 0.5, m))[:, None] * across
        size = rng.uniform(0.03, 0.08, m)
        centre = np.column_stack([xy, _ground(config, xy) + 0.2 * size])
        radii = np.column_stack([size, size * rng.uniform(0.7, 1.3, m), 0.7 * size])
        collector.add_ellipsoids(centre, radii, OWNER_VEGETATION, MATERIAL_BARK)   # soil brown
        # Grass tufts.
        k = int(round(level * 20 * span))
        xy = origin + rng.uniform(-0.6, length + 0.6, k)[:, None] * along + \
            (v0 + rng.uniform(-0.5, 0.5, k))[:, None] * across
        h = rng.uniform(0.05, 0.15, k)
        centre, rz = _ellipsoid_on_ground(config, xy, h)
        r = rng.uniform(0.04, 0.08, k)
        collector.add_ellipsoids(centre, np.column_stack([r, r, rz]), OWNER_VEGETATION, MATERIAL_VEGETATION)


def _forest(config, collector):
    """Background forest: trunks and big crowns, 2-4 m apart, in a band around the orchard.

    No forest geometry comes closer than forest_distance to the planted rectangle.
    """
    rng = stream(config.seed, STREAM_FOREST)
    origin, along, across = row_frame(config)
    u0, u1, v0, v1 = orchard_rectangle_uv(config)
    near, far = config.forest_distance, config.forest_distance + config.forest_depth
    gu = np.arange(u0 - far, u1 + far + FOREST_SPACING, FOREST_SPACING)
    gv = np.arange(v0 - far, v1 + far + FOREST_SPACING, FOREST_SPACING)
    uu, vv = np.meshgrid(gu, gv, indexing="ij")
    u = uu.ravel() + rng.uniform(-FOREST_JITTER, FOREST_JITTER, uu.size)
    v = vv.ravel() + rng.uniform(-FOREST_JITTER, FOREST_JITTER, uu.size)
    # Distance outside the planted rectangle (rounded at the corners).
    du = np.maximum(np.maximum(u0 - u, u - u1), 0.0)
    dv = np.maximum(np.maximum(v0 - v, v - v1), 0.0)
    dist = np.hypot(du, dv)
    # Trunks keep a little room for their crowns from the near edge of the band.
    keep = (dist >= near + min(0.5, 0.5 * config.forest_depth)) & (dist <= far)
    u, v, dist = u[keep], v[keep], dist[keep]
    n = len(u)
    if not n:
        return
    xy = origin + u[:, None] * along + v[:, None] * across
    zg = _ground(config, xy)
    height = rng.uniform(FOREST_HEIGHT[0], FOREST_HEIGHT[1], n)
    # Crowns stay beyond forest_distance: their horizontal radius is limited by the trunk's distance.
    r_h = np.minimum(rng.uniform(1.5, 2.5, n), dist - near)
    trunk_r = rng.uniform(0.08, 0.2, n)
    base = np.column_stack([xy, zg - 0.05])
    top = np.column_stack([xy, zg + 0.55 * height])
    collector.add_segments(base, top, trunk_r, 0.6 * trunk_r, SEGMENT_TRUNK, OWNER_FOREST, MATERIAL_FOREST_BARK)
    rz = 0.38 * height
    crown_c = np.column_stack([xy, zg + height - rz])
    crown_r = np.column_stack([r_h * rng.uniform(0.85, 1.15, n), r_h * rng.uniform(0.85, 1.15, n), rz])
    crown_r[:, :2] = np.minimum(crown_r[:, :2], (dist - near)[:, None])
    # A lower side lobe makes the silhouettes irregular; it reaches no farther than the main crown.
    ang = rng.uniform(0.0, 2 * math.pi, n)
    lobe_c = np.column_stack([xy + 0.4 * r_h[:, None] * np.column_stack([np.cos(ang), np.sin(ang)]),
                              zg + 0.5 * height])
    lobe_r = np.column_stack([0.6 * r_h, 0.6 * r_h, 0.25 * height])
    collector.add_ellipsoids(np.concatenate([crown_c, lobe_c]), np.concatenate([crown_r, lobe_r]),
                             OWNER_FOREST, MATERIAL_FOREST_LEAF)


def generate_world(config=None):
    """A World for `config` (default: the paper's 15-tree orchard); same config, same world."""
    config = WorldConfig() if config is None else config
    config.validate()
    slope_x, slope_y = ground_slope(config)
    collector = _Collector()
    trees = []
    for tree_id, (row, slot, x, y, height) in enumerate(_layout(config)):
        z_ground = slope_x * x + slope_y * y
        parts = _grow_tree(config, row, slot, height)
        offset = np.array([x, y, z_ground])
        collector.add_segments(parts.seg_p0 + offset, parts.seg_p1 + offset, parts.seg_r0, parts.seg_r1,
                               parts.seg_kind, tree_id, MATERIAL_BARK)
        collector.add_ellipsoids(parts.ell_center + offset, parts.ell_radii, tree_id, MATERIAL_LEAF)
        trees.append((tree_id, row, slot, x, y, z_ground))
    # Truth is measured after assembly, on exactly the primitives the sensors and collisions see.
    tree_prims = collector.primitives()
    ids = np.arange(len(trees))
    seg_index = indices_by_owner(tree_prims.seg_owner, ids)
    ell_index = indices_by_owner(tree_prims.ell_owner, ids)
    truths = [TreeTruth(id=i, row=row, index_in_row=slot, x=x, y=y, z_ground=zg,
                        **tree_truth_from_geometry(tree_prims, i, x, y, zg, seg_index, ell_index))
              for i, row, slot, x, y, zg in trees]
    _vegetation(config, truths, collector)
    _ground_clutter(config, collector)
    if config.forest:
        _forest(config, collector)
    prims = collector.primitives()

    corners = orchard_corners(config)
    lo_xy = corners.min(axis=0) - config.flight_margin
    hi_xy = corners.max(axis=0) + config.flight_margin
    box = np.array([[lo_xy[0], lo_xy[1]], [hi_xy[0], lo_xy[1]], [hi_xy[0], hi_xy[1]], [lo_xy[0], hi_xy[1]]])
    gz = _ground(config, box)   # planar ground: its extremes over the box are at its corners
    return World(config=config, trees=truths, primitives=prims, slope_x=slope_x, slope_y=slope_y,
                 orchard_corners=corners,
                 bounds_min=np.array([lo_xy[0], lo_xy[1], gz.min()]),
                 bounds_max=np.array([hi_xy[0], hi_xy[1], gz.max() + config.max_altitude]))
