"""camera: one pinhole model, image_geometry's pixel-centre convention, boxes in pixel edges."""
import math

import numpy as np
import pytest

from orchard_plumbing.camera import EDGE_OFFSET, PinholeCamera, depth_to_points, pixel_rays

rospy = pytest.importorskip("rospy")  # message modules come with Debian's python3-* packages
image_geometry = pytest.importorskip("image_geometry")


def test_fov_spans_the_outer_pixel_edges_and_the_axis_is_in_the_middle():
    cam = PinholeCamera.from_fov(640, 480, 87.0, 58.0)
    assert cam.fx == pytest.approx(320.0 / math.tan(math.radians(43.5)))
    assert (cam.cx, cam.cy) == (319.5, 239.5)
    assert cam.hfov_deg == pytest.approx(87.0) and cam.vfov_deg == pytest.approx(58.0)


def test_camera_info_round_trip_and_image_geometry_projects_the_same():
    cam = PinholeCamera.from_fov(848, 480, 87.0, 58.0)
    msg = cam.camera_info("camera_depth_optical_frame", rospy.Time(3))
    assert msg.header.frame_id == "camera_depth_optical_frame" and msg.header.stamp == rospy.Time(3)
    assert msg.P[2] == msg.K[2] and msg.P[6] == msg.K[5]
    assert msg.distortion_model == "plumb_bob" and len(msg.D) == 5
    assert PinholeCamera.from_camera_info(msg) == cam
    model = image_geometry.PinholeCameraModel()
    model.fromCameraInfo(msg)
    points = [(0.3, -0.2, 2.0), (-1.0, 0.5, 4.0), (0.0, 0.0, 1.0)]
    uv, z = cam.project(points)
    for p, (u, v) in zip(points, uv):
        assert (u, v) == pytest.approx(model.project3dToPixel(p), abs=1e-9)
    assert list(z) == [2.0, 4.0, 1.0]
    edges, _ = cam.project_edges(points)
    np.testing.assert_allclose(edges, uv + EDGE_OFFSET)


def test_a_point_behind_the_camera_has_no_pixel():
    uv, _ = PinholeCamera.from_fov(64, 48, 60.0, 45.0).project([[0.1, 0.0, -1.0]])
    assert np.isnan(uv).all()


def test_camera_info_without_calibration_is_refused_by_name():
    from sensor_msgs.msg import CameraInfo
    with pytest.raises(ValueError, match="K is unset"):
        PinholeCamera.from_camera_info(CameraInfo(width=640, height=480))
    with pytest.raises(ValueError, match="image size"):
        PinholeCamera.from_camera_info(CameraInfo(K=[500, 0, 320, 0, 500, 240, 0, 0, 1]))


def test_camera_info_with_k_only_uses_k():
    from sensor_msgs.msg import CameraInfo
    msg = CameraInfo(width=640, height=480, K=[500.0, 0, 319.5, 0, 510.0, 239.5, 0, 0, 1])
    assert PinholeCamera.from_camera_info(msg) == PinholeCamera(640, 480, 500.0, 510.0, 319.5, 239.5)


def test_scaling_keeps_the_pixel_edges():
    cam = PinholeCamera(640, 480, 500.0, 500.0, 319.5, 239.5)
    half = cam.scaled(320, 240)
    assert (half.fx, half.cx, half.cy) == (250.0, 159.5, 119.5)
    # The right edge of the image stays the right edge: u_edge = 640 -> 320.
    assert (cam.width - 0.5 - cam.cx) / cam.fx == pytest.approx((half.width - 0.5 - half.cx) / half.fx)


def test_pixel_rays_and_depth_to_points_agree_bit_for_bit():
    cam = PinholeCamera.from_fov(16, 12, 87.0, 58.0)
    rng = np.random.default_rng(0)
    z = rng.uniform(0.2, 5.0, (12, 16)).astype(np.float32)
    z[0, 0], z[1, 1], z[2, 2], z[3, 3] = 0.0, np.nan, np.inf, -1.0
    points = depth_to_points(z, cam)
    rays = pixel_rays(cam).reshape(12, 16, 3)
    ok = np.isfinite(z) & (z > 0)
    np.testing.assert_array_equal(points[ok], (rays * z[..., None])[ok])
    assert np.isnan(points[~ok]).all() and points.dtype == np.float32
    ranged = depth_to_points(z, cam, depth_min=1.0, depth_max=3.0)
    assert np.isnan(ranged[(z < 1.0) | (z > 3.0)]).all()
    with pytest.raises(ValueError, match="depth image is 16x11"):
        depth_to_points(z[:11], cam)


def test_intrinsics_from_fov_match_the_field_of_view():
    intr = PinholeCamera.from_fov(1280, 720, 87.0, 58.0)
    assert intr.fx == pytest.approx(640.0 / math.tan(math.radians(43.5)))
    assert intr.fy == pytest.approx(360.0 / math.tan(math.radians(29.0)))
    assert (intr.cx, intr.cy) == (639.5, 359.5)
    assert intr.hfov_deg == pytest.approx(87.0) and intr.vfov_deg == pytest.approx(58.0)
    # The outermost pixel edges (u = -0.5 and W - 0.5) lie on the FOV boundary.
    assert math.degrees(math.atan((-0.5 - intr.cx) / intr.fx)) == pytest.approx(-43.5)
    np.testing.assert_allclose(intr.K, [[intr.fx, 0, 639.5], [0, intr.fy, 359.5], [0, 0, 1]])


def test_camera_info_dict_is_plumb_bob_without_distortion():
    intr = PinholeCamera.from_fov(640, 480, 71.2, 58.0)
    info = intr.camera_info_fields()
    assert info["distortion_model"] == "plumb_bob" and info["D"] == [0.0] * 5
    assert (info["width"], info["height"]) == (640, 480)
    assert info["K"] == [intr.fx, 0.0, intr.cx, 0.0, intr.fy, intr.cy, 0.0, 0.0, 1.0]
    assert info["R"] == [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0]
    assert info["P"] == [intr.fx, 0.0, intr.cx, 0.0, 0.0, intr.fy, intr.cy, 0.0, 0.0, 0.0, 1.0, 0.0]


def test_pixel_rays_are_row_major_through_pixel_centres():
    intr = PinholeCamera.from_fov(8, 6, 87.0, 58.0)
    rays = pixel_rays(intr)
    assert rays.shape == (48, 3) and rays.dtype == np.float32
    assert np.all(rays[:, 2] == 1.0)
    np.testing.assert_allclose(rays[1, 0] - rays[0, 0], 1.0 / intr.fx, rtol=1e-6)   # next column
    assert rays[1, 1] == rays[0, 1]
    np.testing.assert_allclose(rays[8, 1] - rays[0, 1], 1.0 / intr.fy, rtol=1e-6)   # next row
    assert rays[0, 0] < 0 and rays[0, 1] < 0          # top left: x right and y down are negative
    assert pixel_rays(intr) is rays                  # cached per intrinsics
    with pytest.raises(ValueError):
        rays[0, 0] = 1.0                                # and read-only


def test_project_inverts_pixel_rays():
    intr = PinholeCamera.from_fov(64, 36, 87.0, 58.0)
    depth = np.random.default_rng(3).uniform(0.3, 5.0, 64 * 36)
    points = pixel_rays(intr) * depth[:, None]
    uv, z = intr.project(points)
    cols, rows = np.meshgrid(np.arange(64), np.arange(36))
    np.testing.assert_allclose(uv[:, 0], cols.ravel(), atol=1e-4)
    np.testing.assert_allclose(uv[:, 1], rows.ravel(), atol=1e-4)
    np.testing.assert_allclose(z, depth, rtol=1e-6)
    uv, _ = intr.project([[0.1, 0.0, -1.0]])
    assert np.isnan(uv).all()                            # behind the camera
