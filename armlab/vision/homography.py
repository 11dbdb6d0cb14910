"""The bird's-eye view: a homography from the (undistorted) camera image to a top-down image of the board.

The view is ``size`` pixels at ``px_per_mm`` with the world point ``centre`` (mm) in its middle, world +x to
the right and +y up, so the board is centred and not stretched (1 px/mm by default).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class BirdsEyeView:
    """Homography ``H`` (undistorted camera px → bird's-eye px) and the bird's-eye image geometry."""

    H: np.ndarray
    size: tuple[int, int] = (1280, 720)
    px_per_mm: float = 1.0
    centre: tuple[float, float] = (0.0, 150.0)

    @property
    def world_to_view(self) -> np.ndarray:
        """3×3 map from world (x, y, 1) on the board to bird's-eye pixels."""
        w, h = self.size
        s = self.px_per_mm
        return np.array([[s, 0.0, w / 2 - s * self.centre[0]], [0.0, -s, h / 2 + s * self.centre[1]], [0, 0, 1.0]])

    def warp(self, undistorted_image: np.ndarray) -> np.ndarray:
        """The bird's-eye image of an undistorted camera image."""
        return cv2.warpPerspective(undistorted_image, self.H, self.size, flags=cv2.INTER_LINEAR)

    def view_to_image(self, pixels) -> np.ndarray:
        """Undistorted camera pixels (N×2) of bird's-eye pixels (N×2)."""
        return _apply(np.linalg.inv(self.H), pixels)


def _apply(H: np.ndarray, pixels) -> np.ndarray:
    pts = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
    homog = np.concatenate([pts, np.ones((len(pts), 1))], axis=1) @ H.T
    return homog[:, :2] / homog[:, 2:3]


def birdseye_view(K: np.ndarray, T_camera_world: np.ndarray, size=(1280, 720), px_per_mm=1.0, centre=(0.0, 150.0)):
    """The bird's-eye view of the board plane z = 0 for a calibrated camera.

    The plane maps into the undistorted image by K·[r1 r2 t]; the view's H is the world→view map times its
    inverse.
    """
    plane_to_image = K @ T_camera_world[:3][:, [0, 1, 3]]
    view = BirdsEyeView(np.eye(3), tuple(size), float(px_per_mm), tuple(centre))
    H = view.world_to_view @ np.linalg.inv(plane_to_image)
    return BirdsEyeView(H / H[2, 2], tuple(size), float(px_per_mm), tuple(centre))
