"""Daylight for the simulated colour camera: sun, sky and haze, one deterministic set per "day".

The paper's test images were taken on another day than its training images (sec. 5, 8), so the
simulator varies the light per ``day``: day 0 is a bright mid-morning, every other day draws sun
position, strength, colour temperature and sometimes an overcast sky from a seed of its own.
Sun azimuth is a compass bearing (0 = north = +y, 90 = east = +x), elevation above the horizon.
"""
import math
from dataclasses import dataclass

import numpy as np

from orchard_plumbing.params import ConfigError, check_int, check_range

# Rec. 709 luminance weights: colour temperature changes hue, not brightness.
_LUMA = np.array([0.2126, 0.7152, 0.0722])


@dataclass
class Lighting:
    sun_azimuth_deg: float = 120.0                 # compass bearing of the sun (deg)
    sun_elevation_deg: float = 40.0                # above the horizon (deg)
    intensity: float = 1.1                         # direct sun on a surface facing it (1 = nominal)
    color_temperature_k: float = 5800.0            # of the direct sun (K)
    ambient: float = 0.2                           # sky light on an upward surface, same scale
    sky_zenith_rgb: tuple = (0.32, 0.52, 0.88)     # display (sRGB) colour in [0, 1]
    sky_horizon_rgb: tuple = (0.74, 0.83, 0.94)
    haze: float = 0.004                            # extinction (1/m) towards the horizon colour
    overcast: bool = False                         # diffuse sky: no sun disc, soft light

    def __post_init__(self):
        self.validate()

    def validate(self, prefix="lighting/"):
        check_range(prefix + "sun_azimuth_deg", self.sun_azimuth_deg, -360.0, 360.0)
        check_range(prefix + "sun_elevation_deg", self.sun_elevation_deg, 0.0, 90.0, low_open=True)
        check_range(prefix + "intensity", self.intensity, 0.0, 5.0)
        check_range(prefix + "color_temperature_k", self.color_temperature_k, 1000.0, 40000.0)
        check_range(prefix + "ambient", self.ambient, 0.0, 2.0)
        check_range(prefix + "haze", self.haze, 0.0, 1.0)
        for name in ("sky_zenith_rgb", "sky_horizon_rgb"):
            value = getattr(self, name)
            if len(value) != 3 or not all(isinstance(c, (int, float)) and 0.0 <= c <= 1.0 for c in value):
                raise ConfigError(prefix + name, value, "three numbers in [0, 1]")

    def sun_direction(self):
        """Unit vector from the scene towards the sun, map frame."""
        az, el = math.radians(self.sun_azimuth_deg), math.radians(self.sun_elevation_deg)
        return np.array([math.sin(az) * math.cos(el), math.cos(az) * math.cos(el), math.sin(el)])

    def sun_rgb(self):
        """Direct sun colour times intensity (linear multiplier per channel)."""
        return self.intensity * color_temperature_rgb(self.color_temperature_k)


def color_temperature_rgb(kelvin):
    """RGB multiplier of a black body at ``kelvin`` (1000-40000 K), white at 6500 K, luminance 1.

    Tanner Helland's fit of the black-body locus, normalised so only the hue changes.
    """
    def raw(k):
        t = min(max(float(k), 1000.0), 40000.0) / 100.0
        r = 255.0 if t <= 66 else 329.698727446 * (t - 60) ** -0.1332047592
        g = (99.4708025861 * math.log(t) - 161.1195681661 if t <= 66
             else 288.1221695283 * (t - 60) ** -0.0755148492)
        b = 255.0 if t >= 66 else (0.0 if t <= 19 else 138.5177312231 * math.log(t - 10) - 305.0447927307)
        return np.clip(np.array([r, g, b]), 0.0, 255.0) / 255.0

    rgb = raw(kelvin) / raw(6500.0)
    return rgb / float(_LUMA @ rgb)


def lighting_for_day(day):
    """The Lighting of ``day`` (int >= 0): same day, same light; day 0 is a clear mid-morning."""
    day = check_int("day", day, 0)
    if day == 0:
        return Lighting()
    rng = np.random.default_rng([0x0DA7, day])
    overcast = bool(rng.random() < 0.3)
    elevation = float(rng.uniform(20.0, 70.0))
    # Why 60-300: an orchard is scouted in daylight, with the sun from east through south to west.
    azimuth = float(rng.uniform(60.0, 300.0))
    temperature = float(rng.uniform(4000.0, 7500.0))
    if overcast:
        # Clouds: weak grey-white direct light, strong ambient, more haze, pale sky.
        intensity = float(rng.uniform(0.6, 0.75))
        ambient = float(rng.uniform(0.45, 0.6))
        haze = float(rng.uniform(0.008, 0.015))
        grey = float(rng.uniform(0.6, 0.78))
        zenith = (grey * 0.95, grey * 0.98, grey * 1.05)
        horizon = (grey * 1.08, grey * 1.1, grey * 1.12)
        temperature = float(rng.uniform(6000.0, 7500.0))
    else:
        intensity = float(rng.uniform(0.8, 1.3))
        ambient = float(rng.uniform(0.15, 0.25))
        haze = float(rng.uniform(0.002, 0.006))
        blue = float(rng.uniform(0.8, 1.0))
        zenith = (0.32 * blue, 0.52 * blue, 0.88 * blue + 0.1 * (1 - blue))
        horizon = (0.72 + 0.05 * (1 - blue), 0.82, 0.93)
    return Lighting(sun_azimuth_deg=azimuth, sun_elevation_deg=elevation, intensity=intensity,
                    color_temperature_k=temperature, ambient=ambient,
                    sky_zenith_rgb=tuple(float(c) for c in np.clip(zenith, 0, 1)),
                    sky_horizon_rgb=tuple(float(c) for c in np.clip(horizon, 0, 1)),
                    haze=haze, overcast=overcast)
