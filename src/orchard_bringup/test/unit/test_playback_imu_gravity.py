"""The camera's pitch and roll from accelerometer samples: known poses back, bad streams refused."""
import math

import numpy as np
import pytest

from orchard_bringup.playback.camera_pose import fixed_camera_transform
from orchard_bringup.playback.imu_gravity import G, GravityError, gravity_from_accel


def _specific_force(pitch_deg, roll_deg, n=200, noise=0.05, seed=0):
    """What a resting accelerometer in the optical frame of camera_link = Ry(pitch) Rx(roll) reads."""
    p, r = math.radians(pitch_deg), math.radians(roll_deg)
    up_link = np.array([-math.sin(p), math.sin(r) * math.cos(p), math.cos(r) * math.cos(p)])
    up_optical = np.array([-up_link[1], -up_link[2], up_link[0]])
    rng = np.random.default_rng(seed)
    return G * up_optical + rng.normal(0.0, noise, (n, 3))


@pytest.mark.parametrize("pitch, roll", [(0.0, 0.0), (15.0, 0.0), (-20.0, 0.0), (30.0, 5.0), (0.0, -8.0)])
def test_a_resting_camera_gives_its_pitch_and_roll(pitch, roll):
    g = gravity_from_accel(_specific_force(pitch, roll))
    assert g.pitch_deg == pytest.approx(pitch, abs=0.1) and g.roll_deg == pytest.approx(roll, abs=0.1)
    assert g.samples == 200 and g.magnitude == pytest.approx(G, abs=0.05)


def test_level_d435i_reads_minus_g_along_optical_y():
    g = gravity_from_accel([[0.0, -G, 0.0]] * 20)
    assert (g.pitch_deg, g.roll_deg) == (pytest.approx(0.0), pytest.approx(0.0))


def test_the_pitch_agrees_with_the_fixed_camera_transform():
    g = gravity_from_accel(_specific_force(25.0, 0.0, noise=0.0))
    _, q = fixed_camera_transform(g.pitch_deg, 1.2)
    assert 2.0 * math.degrees(math.asin(q[1])) == pytest.approx(25.0, abs=1e-6)


@pytest.mark.parametrize("samples, why", [
    ([[0.0, -G, 0.0]] * 5, "fewer than 10"),
    ([[0.0, -2.0, 0.0]] * 50, "not gravity"),
    (np.vstack([_specific_force(0, 0, 50), _specific_force(60, 0, 50)]), "scatter"),
    ([[float("nan")] * 3] * 50, "0 finite"),
])
def test_a_stream_that_is_not_gravity_is_refused_with_the_reason(samples, why):
    with pytest.raises(GravityError, match=why):
        gravity_from_accel(samples)


def _bag_with_accel(tmp_path, pitch, roll, n=300):
    import rosbag
    import rospy
    from sensor_msgs.msg import Imu
    from test_playback_inspection import write_bag
    path = write_bag(str(tmp_path / "rs.bag"))
    with rosbag.Bag(path, "a") as bag:
        for k, (x, y, z) in enumerate(_specific_force(pitch, roll, n)):
            m = Imu()
            m.header.stamp = rospy.Time(10, k * 5000000)
            m.header.frame_id = "camera_accel_optical_frame"
            m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z = x, y, z
            bag.write("/camera/accel/sample", m, m.header.stamp)
    return path


def test_playback_places_a_bag_without_tf_with_its_accelerometer(tmp_path):
    from orchard_bringup.playback.bag_inspection import ACCEL_SAMPLE, inspect_bag
    from orchard_bringup.playback.camera_pose import camera_attitude
    info = inspect_bag(_bag_with_accel(tmp_path, 12.0, -3.0, n=500))
    assert len(info.accel["/camera/accel/sample"]) == ACCEL_SAMPLE
    pitch, roll, how = camera_attitude(info, "auto", camera_pitch=0.0)
    assert pitch == pytest.approx(12.0, abs=0.2) and roll == pytest.approx(-3.0, abs=0.2)
    assert how.startswith("gravity from /camera/accel/sample: pitch 12.0 deg")
    assert camera_attitude(info, "pitch", camera_pitch=5.0)[:2] == (5.0, 0.0)


def test_without_an_accelerometer_auto_uses_camera_pitch_and_imu_refuses(tmp_path):
    from orchard_bringup.playback.bag_inspection import inspect_bag
    from orchard_bringup.playback.camera_pose import camera_attitude
    from orchard_bringup.playback.errors import PlaybackError
    from test_playback_inspection import write_bag
    info = inspect_bag(write_bag(str(tmp_path / "plain.bag")))
    pitch, roll, how = camera_attitude(info, "auto", camera_pitch=7.0)
    assert (pitch, roll) == (7.0, 0.0) and "the bag has no accelerometer" in how
    with pytest.raises(PlaybackError, match="gravity imu: the bag has no accelerometer"):
        camera_attitude(info, "imu", camera_pitch=7.0)


def test_a_rolled_camera_link_maps_the_measured_up_to_the_map_up():
    from orchard_plumbing import transforms
    g = gravity_from_accel(_specific_force(20.0, 10.0, noise=0.0))
    t, q = fixed_camera_transform(g.pitch_deg, 1.0, g.roll_deg)
    R = transforms.matrix_from_quaternion(t, q)[:3, :3]
    up_optical = _specific_force(20.0, 10.0, n=1, noise=0.0)[0] / G
    up_link = np.array([up_optical[2], -up_optical[0], -up_optical[1]])
    assert np.allclose(R @ up_link, [0.0, 0.0, 1.0], atol=1e-9)


def test_the_gravity_parameter_is_checked():
    from orchard_bringup.playback.config import PlaybackConfig
    from orchard_bringup.playback.errors import PlaybackError
    with pytest.raises(PlaybackError, match="parameter gravity is 'level'"):
        PlaybackConfig.from_dict({"bag": "x.bag", "output": "/tmp/x", "gravity": "level"})
