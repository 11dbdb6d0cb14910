"""Pinhole camera with lens distortion: pixels ↔ normalised rays ↔ camera-frame points (px, mm).

The camera frame is OpenCV's: x right, y down, z forward along the optical axis; depth is the z coordinate.
"""

from __future__ import annotations

import cv2
import numpy as np


def undistort_pixels(pixels: np.ndarray, K: np.ndarray, distortion: np.ndarray) -> np.ndarray:
    """Normalised image coordinates (N×2, x/z and y/z) of raw pixels (N×2), lens distortion removed."""
    pts = np.asarray(pixels, dtype=np.float64).reshape(-1, 1, 2)
    if distortion is None or not np.any(distortion):
        Kinv = np.linalg.inv(K)
        homog = np.concatenate([pts.reshape(-1, 2), np.ones((pts.shape[0], 1))], axis=1)
        return (homog @ Kinv.T)[:, :2]
    return cv2.undistortPoints(pts, K, np.asarray(distortion, dtype=np.float64)).reshape(-1, 2)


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


def back_project(pixels: np.ndarray, depth_mm: np.ndarray, K: np.ndarray, distortion: np.ndarray) -> np.ndarray:
    """Camera-frame points (N×3, mm) of raw pixels (N×2) at depths (N,) along the optical axis."""
    rays = undistort_pixels(pixels, K, distortion)
    depth = np.asarray(depth_mm, dtype=np.float64).reshape(-1, 1)
    return np.concatenate([rays * depth, depth], axis=1)


def sample_depth(depth_mm: np.ndarray, pixel, radius: int = 2) -> float:
    """Median of the valid (non-zero) depths in a (2r+1)² patch around a pixel; 0 if none (mm)."""
    u, v = int(round(float(pixel[0]))), int(round(float(pixel[1])))
    h, w = depth_mm.shape
    patch = depth_mm[max(0, v - radius) : min(h, v + radius + 1), max(0, u - radius) : min(w, u + radius + 1)]
    valid = patch[patch > 0]
    return float(np.median(valid)) if valid.size else 0.0
