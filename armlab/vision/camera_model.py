"""Pinhole camera with lens distortion: pixels ↔ normalised rays ↔ camera-frame points ↔ world points (px, mm).

The camera frame is OpenCV's: x right, y down, z forward along the optical axis; depth is the z coordinate. A
camera's pose is ``T_camera_world`` (world → camera, the lab's extrinsic E).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from armlab.kinematics.transforms import invert


def undistort_pixels(pixels: np.ndarray, K: np.ndarray, distortion: np.ndarray) -> np.ndarray:
    """Normalised image coordinates (N×2, x/z and y/z) of raw pixels (N×2), lens distortion removed.

    Without distortion this is K⁻¹, skew included; with it, OpenCV's undistortion, which ignores K's skew.
    """
    pts = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
    if distortion is None or not np.any(distortion):
        normalised = np.empty_like(pts)
        normalised[:, 1] = (pts[:, 1] - K[1, 2]) / K[1, 1]
        normalised[:, 0] = (pts[:, 0] - K[0, 2] - K[0, 1] * normalised[:, 1]) / K[0, 0]
        return normalised
    return cv2.undistortPoints(pts.reshape(-1, 1, 2), K, np.asarray(distortion, dtype=np.float64)).reshape(-1, 2)


def distort_normalised(normalised: np.ndarray, K: np.ndarray, distortion: np.ndarray) -> np.ndarray:
    """Raw pixels (N×2) of normalised image coordinates (N×2), with lens distortion applied."""
    pts = np.asarray(normalised, dtype=np.float64).reshape(-1, 2)
    homog = np.concatenate([pts, np.ones((pts.shape[0], 1))], axis=1)
    zero = np.zeros(3)
    dist = np.zeros(5) if distortion is None else np.asarray(distortion, dtype=np.float64)
    projected, _ = cv2.projectPoints(homog, zero, zero, K, dist)
    return projected.reshape(-1, 2)


def project_points(points_camera: np.ndarray, K: np.ndarray, distortion: np.ndarray) -> np.ndarray:
    """Raw pixels (N×2) of camera-frame points (N×3, mm; z > 0)."""
    pts = np.asarray(points_camera, dtype=np.float64).reshape(-1, 3)
    return distort_normalised(pts[:, :2] / pts[:, 2:3], K, distortion)


def project_world(points, T_camera_world: np.ndarray, K: np.ndarray, distortion: np.ndarray) -> np.ndarray:
    """Raw pixels (N×2) of world points (N×3, mm) seen by a camera at pose ``T_camera_world``."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    return project_points(pts @ T_camera_world[:3, :3].T + T_camera_world[:3, 3], K, distortion)


def back_project(pixels: np.ndarray, depth_mm: np.ndarray, K: np.ndarray, distortion: np.ndarray) -> np.ndarray:
    """Camera-frame points (N×3, mm) of raw pixels (N×2) at depths (N,) along the optical axis."""
    rays = undistort_pixels(pixels, K, distortion)
    depth = np.asarray(depth_mm, dtype=np.float64).reshape(-1, 1)
    return np.concatenate([rays * depth, depth], axis=1)


@dataclass(frozen=True, eq=False)
class WorldRays:
    """The rays of N raw pixels from a camera at a pose (world frame, mm).

    ``normalised`` (N×2): the undistorted (xₙ, yₙ); ``directions`` (N×3): R_world_camera·(xₙ, yₙ, 1), the world
    step of one mm of depth along the optical axis; ``centre`` (3,): the camera's centre. The point at depth d
    (mm) is centre + d·direction.
    """

    normalised: np.ndarray
    directions: np.ndarray
    centre: np.ndarray

    def at_depth(self, depth_mm) -> np.ndarray:
        """World points (N×3, mm) at depths (N,, mm along the optical axis)."""
        return self.centre + np.asarray(depth_mm, dtype=np.float64).reshape(-1, 1) * self.directions

    def depth_on_plane(self, z: float) -> np.ndarray:
        """Depths (N,, mm along the optical axis) at which the rays meet the plane at height ``z`` (mm); NaN for
        a ray that meets it behind the camera or never."""
        with np.errstate(divide="ignore", invalid="ignore"):
            depth = (z - self.centre[2]) / self.directions[:, 2]
            return np.where(depth > 0, depth, np.nan)

    @property
    def slopes(self) -> np.ndarray:
        """(D_x/D_z, D_y/D_z) (N×2) of each ray: how far it runs in x and y per mm it falls in world z."""
        return self.directions[:, :2] / self.directions[:, 2:3]


def world_rays(pixels, T_camera_world: np.ndarray, K: np.ndarray, distortion: np.ndarray) -> WorldRays:
    """The world rays of raw pixels (N×2) of a camera at pose ``T_camera_world``."""
    normalised = undistort_pixels(pixels, K, distortion)
    T_world_camera = invert(T_camera_world)
    homogeneous = np.column_stack([normalised, np.ones(len(normalised))])
    return WorldRays(normalised, homogeneous @ T_world_camera[:3, :3].T, T_world_camera[:3, 3])


def sample_depth(depth_mm: np.ndarray, pixel, radius: int = 2) -> float:
    """Median of the valid (non-zero) depths in a (2r+1)² patch around a pixel; 0 if none (mm)."""
    u, v = int(round(float(pixel[0]))), int(round(float(pixel[1])))
    h, w = depth_mm.shape
    patch = depth_mm[max(0, v - radius) : min(h, v + radius + 1), max(0, u - radius) : min(w, u + radius + 1)]
    valid = patch[patch > 0]
    return float(np.median(valid)) if valid.size else 0.0
