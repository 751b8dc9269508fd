"""Daylight per day: deterministic, varied within the documented ranges."""
import numpy as np
import pytest

from orchard_plumbing.params import ConfigError
from orchard_sim.lighting import Lighting, color_temperature_rgb, lighting_for_day

_LUMA = np.array([0.2126, 0.7152, 0.0722])


def test_day_zero_is_a_bright_clear_mid_morning():
    day0 = lighting_for_day(0)
    assert day0 == Lighting()
    assert not day0.overcast and day0.intensity >= 1.0
    assert 90 <= day0.sun_azimuth_deg <= 150 and 30 <= day0.sun_elevation_deg <= 50


def test_same_day_same_light_and_days_differ():
    assert lighting_for_day(7) == lighting_for_day(7)
    days = [lighting_for_day(d) for d in range(1, 21)]
    assert len({(l.sun_azimuth_deg, l.sun_elevation_deg, l.intensity) for l in days}) == 20
    assert lighting_for_day(1) != lighting_for_day(0)


def test_days_stay_in_the_documented_ranges_and_are_sometimes_overcast():
    days = [lighting_for_day(d) for d in range(1, 201)]
    for l in days:
        assert 20.0 <= l.sun_elevation_deg <= 70.0
        assert 0.6 <= l.intensity <= 1.3
        assert 4000.0 <= l.color_temperature_k <= 7500.0
        l.validate()
    overcast = sum(l.overcast for l in days)
    assert 20 < overcast < 100
    spread = np.ptp([l.sun_elevation_deg for l in days])
    assert spread > 40


def test_overcast_days_are_diffuse():
    days = [lighting_for_day(d) for d in range(1, 60)]
    cloudy = [l for l in days if l.overcast]
    clear = [l for l in days if not l.overcast]
    assert min(l.ambient for l in cloudy) > max(l.ambient for l in clear)
    assert max(l.intensity for l in cloudy) < np.mean([l.intensity for l in clear])


def test_color_temperature_changes_hue_not_brightness():
    warm, white, cold = color_temperature_rgb(4000), color_temperature_rgb(6500), color_temperature_rgb(7500)
    np.testing.assert_allclose(white, [1, 1, 1], atol=1e-9)
    for c in (warm, white, cold):
        assert _LUMA @ c == pytest.approx(1.0)
    assert warm[0] > warm[2] and cold[2] > cold[0]


def test_sun_direction_is_a_compass_bearing():
    east = Lighting(sun_azimuth_deg=90.0, sun_elevation_deg=30.0).sun_direction()
    np.testing.assert_allclose(east, [np.cos(np.radians(30)), 0, 0.5], atol=1e-12)
    north = Lighting(sun_azimuth_deg=0.0, sun_elevation_deg=60.0).sun_direction()
    assert north[1] > 0 and abs(north[0]) < 1e-12 and np.linalg.norm(north) == pytest.approx(1.0)


def test_bad_day_and_bad_lighting_are_refused():
    with pytest.raises(ConfigError):
        lighting_for_day(-1)
    with pytest.raises(ConfigError) as err:
        Lighting(sun_elevation_deg=0.0)
    assert err.value.param == "lighting/sun_elevation_deg"
    with pytest.raises(ConfigError):
        Lighting(sky_zenith_rgb=(0.2, 0.3))
