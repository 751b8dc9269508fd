"""Colour of the simulated D435i's RGB stream: sun + sky light on textured materials, sky, haze.

Colours are display RGB in [0, 1] until ``to_uint8``. A hit's colour is
``albedo * texture * (sun * max(0, n.l) * lit + ambient sky light)``, blended towards the horizon
colour with distance (haze, which mostly greys the far forest). Textures are procedural and keyed
on the hit position in the map, not on the pixel, so a bark stripe stays put as the camera moves;
the same world and lighting always give the same image (up to the sensor noise, seeded).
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
    W.MATERIAL_GROUND:      (0.03, 0.35,  0.0,   0.0,   1.2,   0.25,  0.45, (0.7, 0.25, -0.5),  0.0),
    W.MATERIAL_BARK:        (0.012, 0.25, 90.0,  0.22,  0.0,   0.0,   0.15, (0.4, 0.2, -0.3),   0.0),
    W.MATERIAL_LEAF:        (0.025, 0.45, 0.0,   0.0,   6.0,   0.15,  0.5,  (0.8, 0.35, -0.6),  0.35),
    W.MATERIAL_VEGETATION:  (0.03, 0.40,  0.0,   0.0,   3.0,   0.2,   0.4,  (0.6, 0.3, -0.4),   0.25),
    W.MATERIAL_FOREST_BARK: (0.05, 0.20,  35.0,  0.15,  0.0,   0.0,   0.1,  (0.3, 0.1, -0.2),   0.0),
    W.MATERIAL_FOREST_LEAF: (0.10, 0.35,  0.0,   0.0,   1.5,   0.2,   0.35, (0.5, 0.3, -0.4),   0.2),
}
_DEFAULT_MATERIAL = (0.05, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0, (0.0, 0.0, 0.0), 0.0)


def _material_tables():
    n = max(_MATERIALS) + 2
    rows = [_MATERIALS.get(i, _DEFAULT_MATERIAL) for i in range(n - 1)] + [_DEFAULT_MATERIAL]
    col = lambda k: np.array([r[k] for r in rows], dtype=np.float32)  # noqa: E731
    return {"cell": col(0), "cell_amp": col(1), "stripe_freq": col(2), "stripe_amp": col(3),
            "patch_freq": col(4), "patch_amp": col(5), "tint_amp": col(6),
            "tint_dir": np.array([r[7] for r in rows], dtype=np.float32), "translucency": col(8)}


_TABLES = _material_tables()
_UNKNOWN = len(_TABLES["cell"]) - 1


def _hash01(ix, salt):
    """Deterministic pseudo-random float32 in [0, 1) per integer cell (N, 3) (xorshift-multiply)."""
    u = ix.astype(np.int32).view(np.uint32)
    h = (u[:, 0] * np.uint32(0x8DA6B343)) ^ (u[:, 1] * np.uint32(0xD8163841)) \
        ^ (u[:, 2] * np.uint32(0xCB1AB31F)) ^ np.uint32(salt)
    h ^= h >> np.uint32(15)
    h *= np.uint32(0x2C1B3C6D)
    h ^= h >> np.uint32(12)
    h *= np.uint32(0x297A2D39)
    h ^= h >> np.uint32(15)
    return (h >> np.uint32(8)).astype(np.float32) * np.float32(1.0 / (1 << 24))


def texture(points, material_index):
    """(N, 3) float32 colour multiplier of the procedural texture at map points (N, 3).

    material_index: (N,) row of the material table (``Shader`` maps MATERIAL_* codes to it).
    """
    p = np.asarray(points, dtype=np.float32)
    m = material_index
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    cells = np.floor(p / _TABLES["cell"][m][:, None])
    speckle = _hash01(cells, 0x9E3779B9) - np.float32(0.5)
    hue = _hash01(cells, 0x7F4A7C15) - np.float32(0.5)
    # Why horizontal position: on a vertical stem it varies around the trunk, giving vertical stripes.
    stripes = np.sin(_TABLES["stripe_freq"][m] * (0.8 * x + 0.6 * y) + 1.7 * np.sin(9.0 * z + 2.0 * x))
    f = _TABLES["patch_freq"][m]
    patches = np.sin(f * (x + 0.37 * y + 0.2 * z)) * np.sin(f * (0.61 * y - 0.29 * x) + 1.3)
    bright = (1.0 + _TABLES["cell_amp"][m] * speckle + _TABLES["stripe_amp"][m] * stripes
              + _TABLES["patch_amp"][m] * patches)
    tint = 1.0 + (_TABLES["tint_amp"][m] * hue)[:, None] * _TABLES["tint_dir"][m]
    return (np.maximum(bright, 0.05)[:, None] * tint).astype(np.float32)


class Shader:
    """Shading of one mesh under one Lighting; ``Renderer`` feeds it ray hits."""

    def __init__(self, mesh, lighting, sensor_noise_levels=3):
        """sensor_noise_levels: half-width of the uniform per-channel noise, in 8-bit levels."""
        v = np.asarray(mesh.vertices, dtype=np.float64)
        tri = np.asarray(mesh.triangles)
        n = np.cross(v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]])
        norm = np.linalg.norm(n, axis=1, keepdims=True)
        n = np.where(norm > 0, n / np.maximum(norm, 1e-30), [0.0, 0.0, 1.0])
        self.tri_normal = n.astype(np.float32)
        self.tri_albedo = np.asarray(mesh.tri_albedo, dtype=np.float32)
        mat = np.asarray(mesh.tri_material, dtype=np.int64)
        self.tri_mat_index = np.where((mat >= 0) & (mat < _UNKNOWN), mat, _UNKNOWN).astype(np.int32)
        self.sensor_noise_levels = int(sensor_noise_levels)
        self.set_lighting(lighting)

    def set_lighting(self, lighting):
        self.lighting = lighting
        self.sun_dir = lighting.sun_direction().astype(np.float32)
        self.sun_rgb = lighting.sun_rgb().astype(np.float32)
        self.zenith = np.asarray(lighting.sky_zenith_rgb, dtype=np.float32)
        self.horizon = np.asarray(lighting.sky_horizon_rgb, dtype=np.float32)
        sky_mean = 0.5 * (self.zenith + self.horizon)
        # Ambient keeps the sky's hue at the brightness given by lighting.ambient.
        self.ambient_rgb = (lighting.ambient * sky_mean / max(float(sky_mean.mean()), 1e-6)).astype(np.float32)

    def sky(self, dirs_unit):
        """(N, 3) colour of the sky seen along map directions (N, 3) unit."""
        d = np.asarray(dirs_unit, dtype=np.float32)
        up = np.clip(d[:, 2], 0.0, 1.0) ** np.float32(0.6)
        col = self.horizon + up[:, None] * (self.zenith - self.horizon)
        below = d[:, 2] < 0
        col[below] *= np.float32(0.85)   # under the horizon (beyond the ground): hazy, a little darker
        if not self.lighting.overcast:
            mu = np.clip(d @ self.sun_dir, 0.0, 1.0)
            glow = 0.9 * mu ** 400 + 0.25 * mu ** 10
            col += glow[:, None] * (self.sun_rgb / max(self.lighting.intensity, 1e-6))
        return col

    def surface(self, points, tri, dirs_unit, distance, sun_visible=None):
        """(N, 3) colour of hits: map points, triangle ids, unit ray directions, ray length (m).

        sun_visible: (N,) 0/1 (or bool), 0 where the sun is blocked (cast shadow); None = no shadows.
        """
        n = self.tri_normal[tri]
        # Why flip: the triangle's side facing the camera is the one lit by the sky.
        facing = np.einsum("ij,ij->i", n, dirs_unit) > 0
        n[facing] *= -1.0
        ndl = n @ self.sun_dir
        m = self.tri_mat_index[tri]
        direct = np.maximum(ndl, 0.0)
        if sun_visible is not None:
            direct = direct * sun_visible
        # Sun through a back-lit leaf clump: soft, so not shadow-tested.
        direct = direct + _TABLES["translucency"][m] * np.maximum(-ndl, 0.0)
        light = direct[:, None] * self.sun_rgb + (0.65 + 0.35 * n[:, 2])[:, None] * self.ambient_rgb
        col = self.tri_albedo[tri] * texture(points, m) * light
        fog = (1.0 - np.exp(-self.lighting.haze * np.asarray(distance, dtype=np.float32)))[:, None]
        return col + fog * (self.horizon - col)

    def to_uint8(self, rgb, rng):
        """uint8 image of display colours with a little uniform sensor noise (seeded by rng)."""
        img = np.rint(np.clip(rgb, 0.0, 1.0) * 255.0).astype(np.int16)
        if self.sensor_noise_levels > 0 and rng is not None:
            k = self.sensor_noise_levels
            img += rng.integers(-k, k + 1, size=img.shape, dtype=np.int16)
        return np.clip(img, 0, 255).astype(np.uint8)
