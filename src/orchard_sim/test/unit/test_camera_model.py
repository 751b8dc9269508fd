"""Simulated D435i geometry: intrinsics, rays and projection, frames, configuration."""
import dataclasses
import math
import os
import re

import numpy as np
import pytest
import yaml

from orchard_plumbing.transforms import invert
from orchard_sim import camera_model as cm
from orchard_plumbing.params import ConfigError
from orchard_sim.depth_noise import DepthNoiseConfig

CONFIG = os.path.join(os.path.dirname(__file__), "..", "..", "config", "camera.yaml")


def _axes_in_map(T):
    return T[:3, 0], T[:3, 1], T[:3, 2]                  # optical x (right), y (down), z (forward)


def test_gimbal_zero_looks_along_base_x():
    cfg = cm.CameraConfig()
    T = cm.T_map_optical(1.0, 2.0, 3.0, 0.0, 0.0, cfg)
    right, down, forward = _axes_in_map(T)
    np.testing.assert_allclose(forward, [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(right, [0, -1, 0], atol=1e-12)
    np.testing.assert_allclose(down, [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(T[:3, 3], [1.0 + cfg.mount_x, 2.0, 3.0 + cfg.mount_z])
    # Yaw turns it counter-clockwise: yaw pi/2 looks north (+y).
    T = cm.T_map_optical(0, 0, 0, math.pi / 2, 0.0, cfg)
    np.testing.assert_allclose(T[:3, 2], [0, 1, 0], atol=1e-12)


def test_gimbal_pi_half_looks_straight_down_and_positive_pitch_looks_down():
    cfg = cm.CameraConfig()
    T = cm.T_map_optical(0, 0, 5.0, 0.3, math.pi / 2, cfg)
    np.testing.assert_allclose(T[:3, 2], [0, 0, -1], atol=1e-12)
    T = cm.T_map_optical(0, 0, 5.0, 0.0, 0.2, cfg)
    assert T[2, 2] == pytest.approx(-math.sin(0.2))      # forward tilts below the horizon
    assert T[0, 2] == pytest.approx(math.cos(0.2))


def test_colour_optical_frame_sits_along_camera_link_y():
    cfg = cm.CameraConfig()
    T_color = cm.T_map_optical(0, 0, 0, 0.0, 0.0, cfg, stream="color")
    T_depth = cm.T_map_optical(0, 0, 0, 0.0, 0.0, cfg, stream="depth")
    np.testing.assert_allclose(T_color[:3, 3] - T_depth[:3, 3], [0, 0.015, 0], atol=1e-12)
    np.testing.assert_allclose(T_color[:3, :3], T_depth[:3, :3])
    np.testing.assert_allclose(cm.T_link_depth_optical()[:3, :3], cm.R_LINK_OPTICAL)
    with pytest.raises(ValueError):
        cm.T_map_optical(0, 0, 0, 0, 0, cfg, stream="ir")


def test_transforms_are_rigid_and_invert():
    T = cm.T_map_optical(1.0, -2.0, 1.5, 0.7, 0.4, cm.CameraConfig(), stream="color")
    np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-12)
    assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0)
    np.testing.assert_allclose(invert(T) @ T, np.eye(4), atol=1e-12)


def test_config_defaults_are_the_d435i():
    cfg = cm.CameraConfig()
    assert (cfg.depth.width, cfg.depth.height, cfg.depth.hfov_deg, cfg.depth.vfov_deg) == (1280, 720, 87.0, 58.0)
    assert (cfg.color.width, cfg.color.height, cfg.color.hfov_deg, cfg.color.vfov_deg) == (1280, 720, 69.0, 42.0)
    assert cfg.depth_max == 3.0 and cfg.depth_min == 0.28
    assert cfg.depth_intrinsics().width == 1280 and cfg.color_intrinsics().hfov_deg == pytest.approx(69.0)


def test_from_dict_merges_nested_streams_and_fills_the_fov_of_a_resolution():
    cfg = cm.CameraConfig.from_dict({"depth": {"width": 640, "height": 480}, "depth_max": 2.5,
                                     "noise": {"rms_coeff": 0.002}})
    assert (cfg.depth.width, cfg.depth.hfov_deg, cfg.depth.vfov_deg) == (640, 71.2, 58.0)
    assert cfg.depth.fps == 15.0 and cfg.color.width == 1280
    assert cfg.depth_max == 2.5 and cfg.noise.rms_coeff == 0.002 and cfg.noise.dropout_prob == 0.005
    assert cm.CameraConfig.from_dict({}) == cm.CameraConfig()


@pytest.mark.parametrize("values, param", [
    ({"depth_max": 12.0}, "camera/depth_max"),
    ({"depth_max": 0.2}, "camera/depth_max"),
    ({"depth": {"width": 1920, "height": 1080}}, "camera/depth/width"),
    ({"color": {"width": 848, "height": 480}}, "camera/color/width"),
    ({"depth": {"width": 640, "height": 480, "hfov_deg": 87.0}}, "camera/depth/hfov_deg"),
    ({"depth": {"fps": 0}}, "camera/depth/fps"),
    ({"depth": {"shutter": 1}}, "camera/depth/shutter"),
    ({"colour": {}}, "camera/colour"),
    ({"publish_cloud": "yes"}, "camera/publish_cloud"),
    ({"noise": {"rms_coeff": -0.1}}, "camera/noise/rms_coeff"),
    ({"noise": {"seed": -2}}, "camera/noise/seed"),
    ({"noise": {"edge_threshold": 0}}, "camera/noise/edge_threshold"),
])
def test_bad_values_name_the_parameter(values, param):
    with pytest.raises(ConfigError) as err:
        cm.CameraConfig.from_dict(values)
    assert err.value.param == param


def _keys(d, prefix=""):
    out = set()
    for k, v in d.items():
        out |= _keys(v, prefix + k + "/") if isinstance(v, dict) else {prefix + k}
    return out


def test_yaml_documents_every_key_with_its_default():
    with open(CONFIG) as f:
        text = f.read()
    values = yaml.safe_load(text)
    default = cm.CameraConfig()
    # FOVs are optional keys (documented as comments): unset, they follow the resolution, so a
    # launch that only changes width/height gets the D435i's FOV at that resolution.
    fov_keys = {s + "/" + f for s in ("depth", "color") for f in ("hfov_deg", "vfov_deg")}
    assert _keys(values) == _keys(dataclasses.asdict(default)) - fov_keys
    for key in fov_keys:
        assert "# " + key.split("/")[1] + ":" in text, key
    assert cm.CameraConfig.from_dict(values) == default
    small = {"depth": dict(values["depth"], width=640, height=480)}
    assert cm.CameraConfig.from_dict(small).depth.hfov_deg == pytest.approx(71.2, abs=0.5)
    # Every value line carries a "(type, unit, range) meaning" comment.
    for line in text.splitlines():
        if re.match(r"^\s*\w+:\s*[^\s#]", line):          # a key with a value (not a section)
            assert re.search(r"#\s*\(", line), line
    assert "sec. 5" in text and "sec. 9" in text


def test_noise_config_is_part_of_the_camera_config():
    assert isinstance(cm.CameraConfig().noise, DepthNoiseConfig)
