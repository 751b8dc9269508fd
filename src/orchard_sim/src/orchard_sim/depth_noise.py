"""D435i stereo depth error model, depth image encoding and the organized point cloud.

The D435i measures depth by stereo matching, so its error grows with the square of the depth
(sigma_z = z^2 * subpixel / (f * baseline)); it loses pixels at random, in blobs where matching
fails (texture-less or specular patches) and at depth discontinuities (occlusion shadows and
edge fattening). Pixels on a discontinuity that it does not lose may be "flying pixels": the
matching window straddles the front and the back surface and returns a depth between them.
Invalid pixels are 0, as in realsense-ros depth images.
"""
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np
from orchard_plumbing.camera import depth_to_points
from orchard_plumbing.images import to_depth_image_mm  # noqa: F401  (the simulator's depth images)

from orchard_plumbing.params import check_int, check_range, dataclass_from_dict

# Stand-in depth (m) for "no return" when looking for discontinuities: a tree against the sky
# is an edge too.
_FAR = 1.0e4


@dataclass
class DepthNoiseConfig:
    rms_coeff: float = 0.005         # sigma = rms_coeff * z^2 (m): 0.5 cm at 1 m, 2 cm (1 %) at 2 m
    dropout_prob: float = 0.005      # probability of a random invalid pixel
    hole_count: float = 2.0          # mean number of blob holes per frame (Poisson)
    hole_radius_px: float = 8.0      # mean radius of a blob hole (px of the stream)
    edge_threshold: float = 0.08     # depth step (m) to a 4-neighbour that marks a discontinuity
    edge_dropout_prob: float = 0.6   # probability that a pixel on a discontinuity is invalid
    flying_pixel_prob: float = 0.0   # probability that a kept pixel on a discontinuity to a farther
                                     # surface reads a depth between the two (0: the paper's Gazebo camera)
    seed: int = -1                   # noise seed; -1 = the simulator's noise seed (world seed)

    def __post_init__(self):
        self.validate()

    def validate(self, prefix="camera/noise/"):
        check_range(prefix + "rms_coeff", self.rms_coeff, 0.0, 0.1)
        check_range(prefix + "dropout_prob", self.dropout_prob, 0.0, 1.0)
        check_range(prefix + "hole_count", self.hole_count, 0.0, 100.0)
        check_range(prefix + "hole_radius_px", self.hole_radius_px, 0.5, 200.0)
        check_range(prefix + "edge_threshold", self.edge_threshold, 0.0, 10.0, low_open=True)
        check_range(prefix + "edge_dropout_prob", self.edge_dropout_prob, 0.0, 1.0)
        check_range(prefix + "flying_pixel_prob", self.flying_pixel_prob, 0.0, 1.0)
        self.seed = check_int(prefix + "seed", self.seed, -1)

    @classmethod
    def from_dict(cls, values, prefix="camera/noise/"):
        obj = dataclass_from_dict(cls, dict(values or {}), prefix=prefix)
        obj.validate(prefix)
        return obj

    def make_rng(self, fallback_seed=0):
        """The noise generator: seeded with ``seed``, or ``fallback_seed`` when seed is -1."""
        return np.random.default_rng(fallback_seed if self.seed < 0 else self.seed)

    @classmethod
    def noiseless(cls):
        """No noise and no dropouts: depth equals truth within [depth_min, depth_max]."""
        return cls(rms_coeff=0.0, dropout_prob=0.0, hole_count=0.0, edge_dropout_prob=0.0, flying_pixel_prob=0.0)


def noise_reach(cfg, depth_max):
    """Depth (m) beyond which a return can never be valid: depth_max plus 6 sigma of the noise."""
    return depth_max + 6.0 * cfg.rms_coeff * depth_max ** 2 + 0.01


def discontinuities(z, threshold):
    """(H, W) bool: pixels with a 4-neighbour whose depth differs by more than threshold (m).

    Non-finite or non-positive depths count as far away, so silhouettes against the sky are edges.
    """
    zc = np.where(np.isfinite(z) & (z > 0), z, _FAR).astype(np.float32)
    edge = np.zeros(zc.shape, dtype=bool)
    step = np.abs(zc[:, 1:] - zc[:, :-1]) > threshold
    edge[:, 1:] |= step
    edge[:, :-1] |= step
    step = np.abs(zc[1:, :] - zc[:-1, :]) > threshold
    edge[1:, :] |= step
    edge[:-1, :] |= step
    return edge


# Streams of the per-pixel random numbers (render/include/orchard_render/depth.h).
_STREAM_EDGE, _STREAM_GAUSS, _STREAM_DROPOUT = 1, 2, 3
# Streams of the flying-pixel draws (NumPy only: applied after either path, on its output).
_STREAM_FLYING, _STREAM_MIX = 4, 5


@lru_cache(maxsize=1)
def _gauss_table():
    """65536 standard-normal quantiles: a pixel's Gaussian draw is one of them, picked by 16 bits
    of its hash (truncated at +-4.3 sigma, which a 0.5 % z^2 error never reaches in range)."""
    from scipy.special import ndtri
    return ndtri((np.arange(65536) + 0.5) / 65536.0).astype(np.float32)


def _pixel_hash(idx, seed, stream):
    """NumPy twin of orchard_render::pixelHash: uint32 hash of pixel indices under a seed."""
    with np.errstate(over="ignore"):
        h = idx * np.uint32(0x9E3779B1) ^ np.uint32((stream * 0x85EBCA6B) & 0xFFFFFFFF)
        h ^= h >> np.uint32(16)
        h *= np.uint32(0x7FEB352D)
        h ^= h >> np.uint32(15)
        h ^= np.uint32(seed)
        h *= np.uint32(0x846CA68B)
        h ^= h >> np.uint32(16)
    return h


def _uniform01(h):
    return (h >> np.uint32(8)).astype(np.int32).astype(np.float32) * np.float32(1.0 / 16777216.0)


def _noise_numpy(z_true, cfg, seed, depth_min, depth_max):
    h, w = z_true.shape
    valid = np.isfinite(z_true) & (z_true > 0) & (z_true <= noise_reach(cfg, depth_max))
    z = np.where(valid, z_true, np.float32(0.0)).astype(np.float32)
    idx = np.arange(h * w, dtype=np.uint32).reshape(h, w)
    keep = valid
    if cfg.edge_dropout_prob > 0:
        edge = discontinuities(z, cfg.edge_threshold)
        keep &= ~(edge & (_uniform01(_pixel_hash(idx, seed, _STREAM_EDGE)) < np.float32(cfg.edge_dropout_prob)))
    if cfg.rms_coeff > 0:
        g = _gauss_table()[_pixel_hash(idx, seed, _STREAM_GAUSS) >> np.uint32(16)]
        z = z + g * (np.float32(cfg.rms_coeff) * z * z)
    if cfg.dropout_prob > 0:
        keep &= _uniform01(_pixel_hash(idx, seed, _STREAM_DROPOUT)) >= np.float32(cfg.dropout_prob)
    keep &= (z >= np.float32(depth_min)) & (z <= np.float32(depth_max))
    return np.where(keep, z, np.float32(0.0)).astype(np.float32)


def _noise_native(lib, z_true, cfg, seed, depth_min, depth_max):
    h, w = z_true.shape
    params = np.array([cfg.rms_coeff, cfg.dropout_prob, cfg.edge_threshold, cfg.edge_dropout_prob,
                       noise_reach(cfg, depth_max), depth_min, depth_max], dtype=np.float32)
    out = np.empty((h, w), dtype=np.float32)
    lib.orr_depth_noise(np.ascontiguousarray(z_true), w, h, params, seed, _gauss_table(), out)
    return out


def _farther_neighbour(z_true, threshold, reach):
    """(H, W) float32: the depth of the farthest 4-neighbour that lies more than ``threshold``
    behind the pixel and has a return within ``reach``; NaN where there is none (a silhouette
    against the sky has nothing behind it to mix with)."""
    z = np.where(np.isfinite(z_true) & (z_true > 0) & (z_true <= reach), z_true, np.float32(np.nan))
    best = np.full(z.shape, np.nan, dtype=np.float32)
    padded = np.pad(z, 1, constant_values=np.nan)
    h, w = z.shape
    with np.errstate(invalid="ignore"):
        for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
            n = padded[1 + dr:1 + dr + h, 1 + dc:1 + dc + w]
            behind = (n - z > np.float32(threshold)) & ~(n <= best)
            best = np.where(behind, n, best)
    return best


def add_flying_pixels(z, z_true, cfg, seed, depth_min, depth_max):
    """Flying pixels on the valid pixels of noisy depth ``z`` (0 = invalid), in place: a pixel whose
    true depth steps by more than edge_threshold to a farther neighbour reads, with probability
    flying_pixel_prob, its depth plus a uniform share of the step; outside [depth_min, depth_max]
    it becomes invalid. Counter-based draws, as the noise: the same bits on either path."""
    if cfg.flying_pixel_prob <= 0:
        return z
    back = _farther_neighbour(z_true, cfg.edge_threshold, noise_reach(cfg, depth_max))
    h, w = z.shape
    idx = np.arange(h * w, dtype=np.uint32).reshape(h, w)
    fly = (z > 0) & np.isfinite(back)
    fly &= _uniform01(_pixel_hash(idx, seed, _STREAM_FLYING)) < np.float32(cfg.flying_pixel_prob)
    share = _uniform01(_pixel_hash(idx, seed, _STREAM_MIX))
    mixed = z + share * (back - z_true)
    with np.errstate(invalid="ignore"):
        mixed = np.where((mixed >= np.float32(depth_min)) & (mixed <= np.float32(depth_max)), mixed, np.float32(0.0))
    z[fly] = mixed[fly]
    return z


def apply_depth_noise(z_true, cfg, rng, depth_min, depth_max):
    """Noisy D435i depth (H, W) float32 in m, 0 = invalid, from the true depth z_true (H, W) (m,
    along the optical axis), inf (or <= 0) where the ray hit nothing.

    Invalid: no hit, outside [depth_min, depth_max] after noise, random dropouts, blob holes,
    dropouts on discontinuities. Flying pixels on the kept discontinuities (add_flying_pixels).
    The per-pixel draws are counter-based (a hash of the pixel and
    one seed drawn from rng per frame), so the compiled path (liborchard_render) and the NumPy
    one give the same bits, and a draw never depends on what lies beyond the depth reach.
    """
    from . import native
    z_true = np.ascontiguousarray(z_true, dtype=np.float32)
    h, w = z_true.shape
    seed = int(rng.integers(0, 2 ** 32))
    if native.available():
        out = _noise_native(native.library(), z_true, cfg, seed, depth_min, depth_max)
    else:
        out = _noise_numpy(z_true, cfg, seed, depth_min, depth_max)
    add_flying_pixels(out, z_true, cfg, seed, depth_min, depth_max)
    n_holes = rng.poisson(cfg.hole_count) if cfg.hole_count > 0 else 0
    if n_holes:
        mask = np.zeros((h, w), dtype=np.uint8)
        for _ in range(n_holes):
            centre = (int(rng.integers(0, w)), int(rng.integers(0, h)))
            axes = tuple(max(1, int(round(cfg.hole_radius_px * a))) for a in rng.uniform(0.5, 1.5, 2))
            cv2.ellipse(mask, centre, axes, float(rng.uniform(0.0, 180.0)), 0.0, 360.0, 1, -1)
        out[mask != 0] = 0.0
    return out


def depth_to_cloud(z, intr):
    """Organized cloud (H, W, 3) float32 in the optical frame, NaN where invalid.

    z: (H, W) depth along the optical axis, float metres (0 / NaN / inf invalid) or uint16 mm.
    """
    z = np.asarray(z)
    if z.dtype == np.uint16:
        z = z.astype(np.float32) * np.float32(0.001)
    return depth_to_points(z, intr)


def colorize_cloud(cloud, T_color_depth, color_intr, rgb):
    """(H, W, 3) uint8 colour of each cloud point, looked up in the colour image (black where
    invalid or outside it), as realsense-ros textures /camera/depth/color/points.

    cloud: (H, W, 3) depth-optical points (NaN invalid); T_color_depth: depth optical frame in
    the colour optical frame (4x4); rgb: (h, w, 3) colour image of color_intr. A cheap
    alternative to shading the depth rays (Renderer.render_depth with want_rgb).
    """
    p = cloud.reshape(-1, 3).astype(np.float32)
    q = p @ T_color_depth[:3, :3].T.astype(np.float32) + T_color_depth[:3, 3].astype(np.float32)
    out = np.zeros((len(p), 3), dtype=np.uint8)
    with np.errstate(invalid="ignore", divide="ignore"):
        ok = np.isfinite(q[:, 2]) & (q[:, 2] > 0)
        u = np.rint(color_intr.fx * q[:, 0] / q[:, 2] + color_intr.cx)
        v = np.rint(color_intr.fy * q[:, 1] / q[:, 2] + color_intr.cy)
        ok &= (u >= 0) & (u < color_intr.width) & (v >= 0) & (v < color_intr.height)
    idx = np.flatnonzero(ok)
    out[idx] = rgb[v[idx].astype(np.int64), u[idx].astype(np.int64)]
    return out.reshape(cloud.shape)


def pack_cloud(cloud, cloud_rgb):
    """(H, W, 4) float32: PointCloud2's x y z rgb points (rgb: the bits of 0x00RRGGBB, as PCL packs it)."""
    h, w = cloud.shape[:2]
    points = np.empty((h, w, 4), dtype=np.float32)
    points[..., :3] = cloud
    c = cloud_rgb.astype(np.uint32)
    points[..., 3] = ((c[..., 0] << 16) | (c[..., 1] << 8) | c[..., 2]).view(np.float32)
    return points


def coloured_cloud(depth, depth_intr, T_color_depth, color_intr, rgb, packed=False):
    """(cloud, cloud_rgb[, points]): depth_to_cloud and colorize_cloud in one pass, compiled where
    liborchard_render loads (the NumPy functions otherwise); with ``packed``, also the points in
    PointCloud2's layout (``pack_cloud``)."""
    from . import native
    depth = np.ascontiguousarray(depth, dtype=np.float32)
    if not native.available():
        cloud = depth_to_cloud(depth, depth_intr)
        cloud_rgb = colorize_cloud(cloud, T_color_depth, color_intr, rgb)
        return (cloud, cloud_rgb, pack_cloud(cloud, cloud_rgb)) if packed else (cloud, cloud_rgb)
    if depth.shape != (depth_intr.height, depth_intr.width):
        raise ValueError("depth image %s does not match intrinsics %dx%d"
                         % (depth.shape, depth_intr.width, depth_intr.height))
    h, w = depth.shape
    T = np.asarray(T_color_depth, dtype=np.float64)
    cloud = np.empty((h, w, 3), dtype=np.float32)
    cloud_rgb = np.empty((h, w, 3), dtype=np.uint8)
    points = np.empty((h, w, 4), dtype=np.float32) if packed else None
    kd = np.array([depth_intr.fx, depth_intr.fy, depth_intr.cx, depth_intr.cy], dtype=np.float64)
    kc = np.array([color_intr.fx, color_intr.fy, color_intr.cx, color_intr.cy], dtype=np.float64)
    native.library().orr_coloured_cloud(depth, w, h, kd, np.ascontiguousarray(T[:3, :3]),
                                        np.ascontiguousarray(T[:3, 3]), kc, color_intr.width, color_intr.height,
                                        np.ascontiguousarray(rgb, dtype=np.uint8), cloud, cloud_rgb,
                                        points.ctypes.data if packed else None)
    return (cloud, cloud_rgb, points) if packed else (cloud, cloud_rgb)
