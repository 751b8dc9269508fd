"""Colour of the simulated D435i's RGB stream: sun + sky light on textured materials, sky, haze.

A hit's colour is ``albedo * texture * (sun * max(0, n.l) * lit + ambient sky light)``, blended
towards the horizon colour with distance (haze, which mostly greys the far forest). Light is
computed in linear RGB (mesh albedos are linear) and ``to_uint8`` encodes sRGB as a camera does;
Lighting's sky colours are display (sRGB) values, linearised here. Textures are procedural and
keyed on the hit position in the map, not on the pixel, so a bark stripe stays put as the camera
moves; the same world and lighting always give the same image (up to the seeded sensor noise).

Arrays are structure-of-arrays, (3, N): one contiguous row per axis or channel, because numpy is
several times faster on those than on (N, 3) columns, and shading a 1280x720 frame must not cost
much more than ray casting it.
"""
import numpy as np

from . import world as W

# Per-material texture parameters, indexed by world.MATERIAL_* (the last row is for unknown codes):
# cell (m) and cell_amp: speckle of random brightness per cubic cell; stripe_freq (rad/m, on the
# horizontal position) and stripe_amp: vertical bark fissures; patch_freq / patch_amp: large
# smooth variation (dry and lush grass, sunlit crown parts); tint_amp and tint_dir: random hue
# shift per cell (yellowish leaves, dirt among grass); translucency: sun through thin leaves.
_MATERIALS = {
    #                        cell  c_amp  s_freq s_amp  p_freq p_amp  tint  tint_dir            transl
    W.MATERIAL_GROUND:      (0.012, 0.35,  0.0,   0.0,   1.2,   0.25,  0.45, (0.7, 0.25, -0.5),  0.0),
    W.MATERIAL_BARK:        (0.012, 0.25, 90.0,  0.22,  0.0,   0.0,   0.15, (0.4, 0.2, -0.3),   0.0),
    W.MATERIAL_LEAF:        (0.015, 0.45, 0.0,   0.0,   6.0,   0.15,  0.5,  (0.8, 0.35, -0.6),  0.35),
    W.MATERIAL_VEGETATION:  (0.03, 0.40,  0.0,   0.0,   3.0,   0.2,   0.4,  (0.6, 0.3, -0.4),   0.25),
    W.MATERIAL_FOREST_BARK: (0.05, 0.20,  35.0,  0.15,  0.0,   0.0,   0.1,  (0.3, 0.1, -0.2),   0.0),
    W.MATERIAL_FOREST_LEAF: (0.10, 0.35,  0.0,   0.0,   1.5,   0.2,   0.35, (0.5, 0.3, -0.4),   0.2),
}
_DEFAULT_MATERIAL = (0.05, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0, (0.0, 0.0, 0.0), 0.0)


def _material_rows():
    """(n_materials + 1, 10) float32: per material inv_cell, cell_amp, patch_freq, patch_amp,
    tint (3, = tint_amp * tint_dir), translucency, stripe_freq, stripe_amp; last row = unknown."""
    n = max(_MATERIALS) + 1
    rows = [_MATERIALS.get(i, _DEFAULT_MATERIAL) for i in range(n)] + [_DEFAULT_MATERIAL]
    return np.array([[1.0 / r[0], r[1], r[4], r[5], *(r[6] * np.asarray(r[7])), r[8], r[2], r[3]]
                     for r in rows], dtype=np.float32)


_MATERIAL_ROWS = _material_rows()
_UNKNOWN = len(_MATERIAL_ROWS) - 1

# Rows of the per-triangle attribute table (``Shader.gather``): one gather per frame fetches all
# that shading needs of each hit triangle, instead of a gather per quantity.
A_NORMAL, A_ALBEDO, A_INV_CELL, A_CELL_AMP, A_PATCH_FREQ, A_PATCH_AMP = 0, 3, 6, 7, 8, 9
A_TINT, A_TRANSLUCENCY, A_STRIPE_FREQ, A_STRIPE_AMP, N_ATTR = 10, 13, 14, 15, 16


def srgb_to_linear(c):
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(c):
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1.0 / 2.4) - 0.055)


# 12-bit linear -> 8-bit sRGB lookup: a table lookup instead of a power per pixel channel.
_LUT_BITS = 4095
_SRGB_LUT = np.rint(255.0 * linear_to_srgb(np.arange(_LUT_BITS + 1) / _LUT_BITS)).astype(np.int16)


def _hash01(ix, iy, iz, salt):
    """Two deterministic pseudo-random float32 in [0, 1) per integer cell, from one
    xorshift-multiply hash: its high and its low 16 bits."""
    h = (ix.astype(np.int32).view(np.uint32) * np.uint32(0x8DA6B343))
    h ^= iy.astype(np.int32).view(np.uint32) * np.uint32(0xD8163841)
    h ^= iz.astype(np.int32).view(np.uint32) * np.uint32(0xCB1AB31F)
    h ^= np.uint32(salt)
    h ^= h >> np.uint32(15)
    h *= np.uint32(0x2C1B3C6D)
    h ^= h >> np.uint32(12)
    h *= np.uint32(0x297A2D39)
    h ^= h >> np.uint32(15)
    scale = np.float32(1.0 / (1 << 16))
    return (h >> np.uint32(16)).astype(np.float32) * scale, (h & np.uint32(0xFFFF)).astype(np.float32) * scale


def material_index(materials):
    """Row of the material table of each world.MATERIAL_* code (unknown codes share one row)."""
    mat = np.asarray(materials, dtype=np.int64)
    return np.where((mat >= 0) & (mat < _UNKNOWN), mat, _UNKNOWN).astype(np.int32)


def texture(points, a):
    """(3, N) float32 RGB multiplier of the procedural texture at map points (3, N).

    a: (N_ATTR, N) attributes of the hit triangles (``Shader.gather``).
    """
    x, y, z = (np.asarray(c, dtype=np.float32) for c in points)
    inv = a[A_INV_CELL]
    speckle, hue = _hash01(np.floor(x * inv), np.floor(y * inv), np.floor(z * inv), 0x9E3779B9)
    speckle -= np.float32(0.5)
    bright = 1.0 + a[A_CELL_AMP] * speckle
    f = a[A_PATCH_FREQ]
    bright += a[A_PATCH_AMP] * np.sin(f * (x + 0.37 * y + 0.2 * z)) * np.sin(f * (0.61 * y - 0.29 * x) + 1.3)
    bark = np.flatnonzero(a[A_STRIPE_AMP] > 0)
    if bark.size:
        # Why horizontal position: on a vertical stem it varies around the trunk: vertical fissures.
        xb, yb, zb = x[bark], y[bark], z[bark]
        bright[bark] += a[A_STRIPE_AMP, bark] * np.sin(
            a[A_STRIPE_FREQ, bark] * (0.8 * xb + 0.6 * yb) + 1.7 * np.sin(9.0 * zb + 2.0 * xb))
    np.maximum(bright, np.float32(0.05), out=bright)
    hue -= np.float32(0.5)
    tint = a[A_TINT:A_TINT + 3] * hue
    tint += np.float32(1.0)
    tint *= bright
    return tint


class Shader:
    """Shading of one mesh under one Lighting; ``Renderer`` feeds it ray hits:
    ``a = gather(tri)``, ``ndl = face(a, dirs)``, then ``surface(points, a, ndl, distance, lit)``."""

    def __init__(self, mesh, lighting, sensor_noise_levels=3, exposure=0.7):
        """sensor_noise_levels: half-width of the uniform per-channel noise, in 8-bit levels;
        exposure: linear gain before the sRGB encoding (fixed, like a camera on manual exposure)."""
        v = np.asarray(mesh.vertices, dtype=np.float64)
        tri = np.asarray(mesh.triangles)
        n = np.cross(v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]])
        norm = np.linalg.norm(n, axis=1, keepdims=True)
        n = np.where(norm > 0, n / np.maximum(norm, 1e-30), [0.0, 0.0, 1.0])
        attr = np.empty((len(tri), N_ATTR), dtype=np.float32)
        attr[:, A_NORMAL:A_NORMAL + 3] = n
        attr[:, A_ALBEDO:A_ALBEDO + 3] = np.asarray(mesh.tri_albedo, dtype=np.float32)
        attr[:, A_INV_CELL:] = _MATERIAL_ROWS[material_index(mesh.tri_material)]
        self.tri_attr = np.ascontiguousarray(attr.T)                  # (N_ATTR, T): take along axis 1
        self.sensor_noise_levels = int(sensor_noise_levels)
        self.exposure = float(exposure)
        self.set_lighting(lighting)

    def set_lighting(self, lighting):
        self.lighting = lighting
        self.sun_dir = lighting.sun_direction().astype(np.float32)
        self.sun_rgb = lighting.sun_rgb().astype(np.float32)
        self.zenith = srgb_to_linear(lighting.sky_zenith_rgb).astype(np.float32)
        self.horizon = srgb_to_linear(lighting.sky_horizon_rgb).astype(np.float32)
        sky_mean = 0.5 * (self.zenith + self.horizon)
        # Ambient keeps the sky's hue at the brightness given by lighting.ambient.
        self.ambient_rgb = (lighting.ambient * sky_mean / max(float(sky_mean.mean()), 1e-6)).astype(np.float32)

    def sky(self, dirs_unit):
        """(3, N) colour of the sky seen along unit map directions (3, N)."""
        d = np.asarray(dirs_unit, dtype=np.float32)
        up = np.clip(d[2], 0.0, 1.0) ** np.float32(0.6)
        # Under the horizon (beyond the ground's edge): hazy and a little darker.
        dim = np.where(d[2] < 0, np.float32(0.85), np.float32(1.0))
        col = (self.horizon[:, None] + up[None, :] * (self.zenith - self.horizon)[:, None]) * dim
        if not self.lighting.overcast:
            mu = np.clip(self.sun_dir @ d, 0.0, 1.0)
            glow = 0.9 * mu ** 400 + 0.25 * mu ** 10
            col += (self.sun_rgb / max(self.lighting.intensity, 1e-6))[:, None] * glow
        return col

    def gather(self, tri):
        """(N_ATTR, N) attributes of the triangles ``tri`` (normals as stored)."""
        return np.take(self.tri_attr, tri, axis=1)

    def face(self, a, dirs):
        """Turn the normals in ``a`` towards the camera (in place) and return n . sun (N,).

        dirs: (3, N) ray directions (any length).
        """
        n = a[A_NORMAL:A_NORMAL + 3]
        # Why flip: the triangle's side facing the camera is the one lit by the sky.
        n *= np.where(n[0] * dirs[0] + n[1] * dirs[1] + n[2] * dirs[2] > 0, np.float32(-1.0), np.float32(1.0))
        return self.sun_dir @ n

    def surface(self, points, a, ndl, distance, sun_visible=None):
        """(3, N) linear colour of hits: map points (3, N), attributes ``a`` turned by ``face``,
        its n . sun, distance from the camera (N, m).

        sun_visible: (N,) 0/1, 0 where the sun is blocked (cast shadow); None = no shadows.
        """
        direct = np.maximum(ndl, np.float32(0.0))
        if sun_visible is not None:
            direct *= sun_visible
        # Sun through a back-lit leaf clump: soft, so not shadow-tested.
        direct += a[A_TRANSLUCENCY] * np.maximum(-ndl, np.float32(0.0))
        sky_light = np.float32(0.65) + np.float32(0.35) * a[A_NORMAL + 2]
        fog = 1.0 - np.exp(np.float32(-self.lighting.haze) * np.asarray(distance, dtype=np.float32))
        col = texture(points, a)
        for k in range(3):
            c = col[k]
            c *= a[A_ALBEDO + k]
            c *= direct * self.sun_rgb[k] + sky_light * self.ambient_rgb[k]
            c += fog * (self.horizon[k] - c)
        return col

    def shade(self, points, tri, dirs, distance, sun_visible=None):
        """(3, N) linear colour of hits in one call (see gather, face, surface)."""
        a = self.gather(tri)
        return self.surface(points, a, self.face(a, dirs), distance, sun_visible)

    def to_uint8(self, rgb, rng):
        """uint8 sRGB image from linear colours (..., 3), plus a little uniform sensor noise (rng)."""
        x = np.asarray(rgb, dtype=np.float32) * np.float32(_LUT_BITS * self.exposure)
        x += np.float32(0.5)
        np.clip(x, 0.0, float(_LUT_BITS), out=x)
        img = np.take(_SRGB_LUT, x.astype(np.int16))
        if self.sensor_noise_levels > 0 and rng is not None:
            k = self.sensor_noise_levels
            img += rng.integers(-k, k + 1, size=img.shape, dtype=np.int16)
        np.clip(img, 0, 255, out=img)
        return img.astype(np.uint8)
