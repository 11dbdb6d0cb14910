"""Depth calibration: a linear correction of the camera's depth so that the board reads z = 0 (mm).

With the extrinsic known, every board pixel has a predicted depth (where its ray meets the board plane). A
robust least-squares fit of ``predicted = scale · measured + offset`` over the visible board — blocks, the arm
and other things standing on it are rejected as outliers — removes a depth bias and a scale error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armlab.errors import CalibrationError
from armlab.kinematics.transforms import invert
from armlab.vision.camera_model import undistort_pixels

MAX_SCALE_ERROR = 0.05
MAX_OFFSET_MM = 60.0
SAMPLE_STEP_PX = 6
INITIAL_INLIER_MM = 25.0


@dataclass(frozen=True)
class DepthCorrection:
    """corrected depth (mm) = scale · measured depth (mm) + offset_mm; zero stays zero (no data)."""

    scale: float = 1.0
    offset_mm: float = 0.0
    residual_mm: float = 0.0
    samples: int = 0

    def apply(self, depth_mm):
        depth = np.asarray(depth_mm, dtype=np.float64)
        return np.where(depth > 0, depth * self.scale + self.offset_mm, 0.0)


def board_plane_depth(pixels: np.ndarray, T_camera_world: np.ndarray, K, distortion, plane_z: float = 0.0):
    """Depth (mm along the optical axis) at which each pixel's ray meets the plane z = ``plane_z``; NaN if the
    ray points away from it."""
    rays = np.concatenate([undistort_pixels(pixels, K, distortion), np.ones((len(pixels), 1))], axis=1)
    T_wc = invert(T_camera_world)
    direction_z = rays @ T_wc[2, :3]
    with np.errstate(divide="ignore", invalid="ignore"):
        depth = (plane_z - T_wc[2, 3]) / direction_z
    return np.where(depth > 0, depth, np.nan)


def board_pixels(T_camera_world, K, distortion, shape, extent_x, extent_y, step: int = SAMPLE_STEP_PX):
    """Pixels (N×2) on a ``step`` grid whose rays hit the board rectangle, with their predicted depths."""
    h, w = shape
    us, vs = np.meshgrid(np.arange(step // 2, w, step), np.arange(step // 2, h, step))
    pixels = np.column_stack([us.ravel(), vs.ravel()]).astype(np.float64)
    depth = board_plane_depth(pixels, T_camera_world, K, distortion)
    rays = np.concatenate([undistort_pixels(pixels, K, distortion), np.ones((len(pixels), 1))], axis=1)
    T_wc = invert(T_camera_world)
    world = (rays * depth[:, None]) @ T_wc[:3, :3].T + T_wc[:3, 3]
    inside = (
        np.isfinite(depth)
        & (world[:, 0] >= extent_x[0]) & (world[:, 0] <= extent_x[1])
        & (world[:, 1] >= extent_y[0]) & (world[:, 1] <= extent_y[1])
    )
    return pixels[inside], depth[inside]


def fit_depth_correction(depth_mm: np.ndarray, T_camera_world, K, distortion, extent_x, extent_y) -> DepthCorrection:
    """The scale and offset that map measured board depth onto the depth the extrinsic predicts.

    Raises CalibrationError when the depth image has no data on the board, or when the fit needs more than a
    5% scale or 60 mm offset — a sign of wrong intrinsics or a wrong extrinsic rather than a depth error.
    """
    pixels, predicted = board_pixels(T_camera_world, K, distortion, depth_mm.shape, extent_x, extent_y)
    measured = depth_mm[pixels[:, 1].astype(int), pixels[:, 0].astype(int)].astype(np.float64)
    valid = measured > 0
    if valid.sum() < 200:
        raise CalibrationError(
            f"the depth image has data at only {int(valid.sum())} board points; check that the depth stream "
            "works and the board is in view, then calibrate again; the previous calibration stays in force"
        )
    m, p = measured[valid], predicted[valid]
    # Start from a pure offset fitted robustly (the median), so the arm and blocks above the board are out from
    # the first least-squares step; then refine scale and offset on the inliers.
    scale, offset = 1.0, float(np.median(p - m))
    keep = np.abs(p - m - offset) < INITIAL_INLIER_MM
    for _ in range(4):
        A = np.column_stack([m[keep], np.ones(keep.sum())])
        (scale, offset), *_ = np.linalg.lstsq(A, p[keep], rcond=None)
        residual = p - (scale * m + offset)
        mad = 1.4826 * np.median(np.abs(residual[keep] - np.median(residual[keep])))
        keep = np.abs(residual) < max(6.0, 3.0 * mad)
    if abs(scale - 1.0) > MAX_SCALE_ERROR or abs(offset + (scale - 1.0) * np.median(m)) > MAX_OFFSET_MM:
        raise CalibrationError(
            f"the measured depth disagrees with the tag-based extrinsic (best fit: depth × {scale:.3f} "
            f"{offset:+.0f} mm); check the camera intrinsics (K) and that the tags are where the board layout "
            "says, then calibrate again; the previous calibration stays in force"
        )
    return DepthCorrection(
        scale=float(scale),
        offset_mm=float(offset),
        residual_mm=float(np.sqrt(np.mean(residual[keep] ** 2))),
        samples=int(keep.sum()),
    )
