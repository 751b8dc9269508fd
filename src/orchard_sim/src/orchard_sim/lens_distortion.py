"""The colour lens's distortion (plumb_bob: k1 k2 p1 p2 k3), as a real D435i's colour stream has.

The renderer draws pinhole images; a ``LensDistortion`` turns one into the raw image the lens
would give with the same K: each raw pixel takes the pinhole pixel along its undistorted ray
(OpenCV's undistortPoints, the inverse of what consumers do with camera_info D), colour
bilinear, depth nearest (no depth between two surfaces is made up). Raw pixels whose ray falls
outside the rendered image are black / no depth. ``pixels`` maps pinhole pixel-edge coordinates
(truth boxes) to raw ones (OpenCV's projectPoints).
"""
import cv2
import numpy as np

from orchard_plumbing.camera import EDGE_OFFSET


class LensDistortion:
    """plumb_bob distortion ``coeffs`` (5 floats) of the camera ``intr`` (PinholeCamera)."""

    def __init__(self, intr, coeffs):
        self.intr = intr
        self.coeffs = np.asarray(coeffs, dtype=np.float64).reshape(-1)
        if self.coeffs.shape != (5,) or not np.all(np.isfinite(self.coeffs)):
            raise ValueError("plumb_bob distortion needs 5 finite coefficients (k1 k2 p1 p2 k3), got %s"
                             % list(coeffs))
        w, h = intr.width, intr.height
        u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
        raw = np.stack([u.ravel(), v.ravel()], axis=1).reshape(-1, 1, 2)
        # Why the criteria: undistortPoints' default 5 iterations leave ~0.1 px at the corners.
        ideal = cv2.undistortPointsIter(raw, intr.K, self.coeffs, np.eye(3), intr.K,
                                        (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 50, 1e-9))
        self.map_x = ideal[:, 0, 0].reshape(h, w).astype(np.float32)
        self.map_y = ideal[:, 0, 1].reshape(h, w).astype(np.float32)

    @classmethod
    def for_coeffs(cls, intr, coeffs):
        """A LensDistortion where a coefficient is non-zero, None for a pinhole lens."""
        return cls(intr, coeffs) if any(float(c) != 0.0 for c in coeffs) else None

    def image(self, rgb):
        """The raw colour image of a pinhole one."""
        return cv2.remap(rgb, self.map_x, self.map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)

    def depth(self, z):
        """The raw (distorted) depth image of a pinhole one (float m); inf (no return) outside it."""
        return cv2.remap(np.ascontiguousarray(z, dtype=np.float32), self.map_x, self.map_y, cv2.INTER_NEAREST,
                         borderMode=cv2.BORDER_CONSTANT, borderValue=float("inf"))

    def pixels(self, x, y):
        """Raw pixel-edge coordinates (x, y) of pinhole pixel-edge coordinates (arrays)."""
        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        rays = np.stack([(x - EDGE_OFFSET - self.intr.cx) / self.intr.fx,
                         (y - EDGE_OFFSET - self.intr.cy) / self.intr.fy, np.ones_like(x)], axis=-1)
        uv, _ = cv2.projectPoints(rays.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), self.intr.K, self.coeffs)
        uv = uv.reshape(x.shape + (2,))
        return uv[..., 0] + EDGE_OFFSET, uv[..., 1] + EDGE_OFFSET
