"""Depth calibration: how the depth stream disagrees with the tag-based camera pose, fitted on the bare board (mm).

A RealSense's depth is registered to its colour image by a factory depth-to-colour transform and the factory
colour intrinsics; with a slightly different K (a team's own checkerboard calibration) or a small error in that
transform, the board the depth sees is tilted against the plane the AprilTags give — 1–3° on real stations — and
shifted along the optical axis. A small rotation ω of the depth cloud about the camera changes a point's depth by
d·(ω_x·yₙ − ω_y·xₙ), which the correction's tilt terms take back out; lens and sensor effects bend it a little
more (a shallow bowl of ~3 mm over the board). The correction keeps each colour pixel's ray and puts the point
back where that ray meets the surface the tags imply::

    d' = d · (scale + t_x·xₙ + t_y·yₙ + c_xx·xₙ² + c_yy·yₙ² + c_xy·xₙ·yₙ) + offset

with (xₙ, yₙ) the pixel's undistorted normalised coordinates. It is fitted by robust least squares over every
board pixel the extrinsic predicts (blocks, the arm and anything else standing on the board are rejected as
outliers). A flat board cannot tell a depth scale error from this tilt and offset (a scaled board is the same
plane moved along its normal), so the scale is held at 1: a 1 % scale error then makes a 38 mm block read 0.4 mm
short. The fit refuses only what no working camera produces: no depth on the board, depth in the wrong units, or
a disagreement far beyond a RealSense's misalignment (wrong intrinsics, tags not where the board layout says).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armlab.errors import CalibrationError
from armlab.vision.camera_model import undistort_pixels, world_rays

MAX_MISALIGNMENT_DEG = 6.0
"""Largest depth-to-colour tilt a working camera shows (real stations: 1–3°)."""
MAX_OFFSET_MM = 60.0
"""Largest shift along the optical axis a working camera shows (real stations: −10 … +26 mm)."""
MAX_BEND_MM = 15.0
"""Largest departure from a plane (mm, over the board) the curvature terms may fit (real stations: ~3 mm)."""
MAX_FLATNESS_MM = 4.0
"""Largest robust spread (mm) of the bare board's residual after correction (real stations: 1.1–1.9 mm)."""
UNITS_RATIO = 1.5
"""Board depth measured over predicted beyond this ratio (either way) means the depth is in other units."""
SAMPLE_STEP_PX = 6
MIN_BOARD_SAMPLES = 200
INLIER_SCHEDULE_MM = (60.0, 25.0, 12.0)
"""Inlier bands of the first robust passes (mm): wide enough for a 3° tilt before it is fitted."""
MIN_INLIER_MM = 3.0


@dataclass(frozen=True)
class DepthCorrection:
    """corrected depth d' = d·(scale + tilt·(xₙ, yₙ) + curvature·(xₙ², yₙ², xₙyₙ)) + offset_mm (mm); zero stays
    zero (no data). ``residual_mm``: RMS of the bare board after correction; ``samples``: board pixels fitted."""

    scale: float = 1.0
    offset_mm: float = 0.0
    tilt: tuple[float, float] = (0.0, 0.0)
    curvature: tuple[float, float, float] = (0.0, 0.0, 0.0)
    residual_mm: float = 0.0
    samples: int = 0

    def gain(self, rays: np.ndarray) -> np.ndarray:
        """The multiplicative factor (N,) for normalised rays (N×2, xₙ, yₙ)."""
        x, y = rays[:, 0], rays[:, 1]
        cxx, cyy, cxy = self.curvature
        return self.scale + self.tilt[0] * x + self.tilt[1] * y + cxx * x * x + cyy * y * y + cxy * x * y

    def apply(self, depth_mm, rays: np.ndarray) -> np.ndarray:
        """Corrected depths (N,, mm) of measured depths (N,) along normalised rays (N×2); 0 stays 0."""
        depth = np.asarray(depth_mm, dtype=np.float64).reshape(-1)
        return np.where(depth > 0, depth * self.gain(rays) + self.offset_mm, 0.0)

    @property
    def misalignment_deg(self) -> tuple[float, float]:
        """The depth cloud's tilt against the tag plane, which the correction undoes: its rotation about the
        camera's x and y axes (deg), measured depth ≈ d·(1 + tan ω_x·yₙ − tan ω_y·xₙ)."""
        return math.degrees(math.atan(-self.tilt[1])), math.degrees(math.atan(self.tilt[0]))

    def describe(self) -> str:
        """One line for people: the misalignment and the offset."""
        about_x, about_y = self.misalignment_deg
        return (f"depth tilted {about_x:+.2f}° about x, {about_y:+.2f}° about y, shifted {self.offset_mm:+.1f} mm "
                f"(board residual {self.residual_mm:.1f} mm)")


def check_depth_correction(correction: DepthCorrection) -> None:
    """Raise ValueError unless ``correction`` holds finite numbers a working camera's fit gives: a scale within
    ``UNITS_RATIO`` of 1, an offset within ``MAX_OFFSET_MM``, a tilt within ``MAX_MISALIGNMENT_DEG``, a
    non-negative residual and sample count."""
    numbers = (correction.scale, correction.offset_mm, *correction.tilt, *correction.curvature, correction.residual_mm)
    if len(correction.tilt) != 2 or len(correction.curvature) != 3 or not all(map(math.isfinite, numbers)):
        raise ValueError("the depth correction needs finite numbers: a scale, an offset, 2 tilts and 3 curvatures")
    if not 1 / UNITS_RATIO <= correction.scale <= UNITS_RATIO:
        raise ValueError(f"the depth correction's scale {correction.scale:g} is not near 1 "
                         f"({1 / UNITS_RATIO:.2g} … {UNITS_RATIO:g})")
    if abs(correction.offset_mm) > MAX_OFFSET_MM:
        raise ValueError(f"the depth correction's offset {correction.offset_mm:+g} mm is beyond ±{MAX_OFFSET_MM:g} mm")
    if math.hypot(*correction.misalignment_deg) > MAX_MISALIGNMENT_DEG:
        raise ValueError(f"the depth correction's tilt is beyond {MAX_MISALIGNMENT_DEG:g}°")
    if correction.residual_mm < 0 or correction.samples < 0:
        raise ValueError("the depth correction's residual and samples cannot be negative")


def board_pixels(T_camera_world, K, distortion, shape, extent_x, extent_y, step: int = SAMPLE_STEP_PX):
    """Pixels (N×2) on a ``step`` grid whose rays hit the board rectangle, with their predicted depths."""
    h, w = shape
    us, vs = np.meshgrid(np.arange(step // 2, w, step), np.arange(step // 2, h, step))
    pixels = np.column_stack([us.ravel(), vs.ravel()]).astype(np.float64)
    rays = world_rays(pixels, T_camera_world, K, distortion)
    depth = rays.depth_on_plane(0.0)
    world = rays.at_depth(depth)
    inside = (
        np.isfinite(depth)
        & (world[:, 0] >= extent_x[0]) & (world[:, 0] <= extent_x[1])
        & (world[:, 1] >= extent_y[0]) & (world[:, 1] <= extent_y[1])
    )
    return pixels[inside], depth[inside]


def _design(measured: np.ndarray, rays: np.ndarray) -> np.ndarray:
    """Columns of the fit: d·xₙ, d·yₙ, d·xₙ², d·yₙ², d·xₙyₙ, 1."""
    x, y = rays[:, 0], rays[:, 1]
    return np.column_stack([measured * x, measured * y, measured * x * x, measured * y * y, measured * x * y,
                            np.ones(len(measured))])


def _robust_fit(A: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Least squares with shrinking inlier bands, then 3 × the robust spread: (coefficients, residuals, inliers)."""
    keep = np.abs(target - np.median(target)) < INLIER_SCHEDULE_MM[0]
    bands = list(INLIER_SCHEDULE_MM[1:]) + [None] * 4
    coefficients = np.zeros(A.shape[1])
    residual = target.copy()
    for band in bands:
        if keep.sum() < A.shape[1] * 10:
            break
        coefficients, *_ = np.linalg.lstsq(A[keep], target[keep], rcond=None)
        residual = target - A @ coefficients
        if band is None:
            spread = 1.4826 * np.median(np.abs(residual[keep] - np.median(residual[keep])))
            band = max(MIN_INLIER_MM, 3.0 * spread)
        keep = np.abs(residual) < band
    return coefficients, residual, keep


def _units_check(measured: np.ndarray, predicted: np.ndarray) -> None:
    ratio = float(np.median(measured) / np.median(predicted))
    if ratio > UNITS_RATIO or ratio < 1.0 / UNITS_RATIO:
        raise CalibrationError(
            f"the depth image puts the board at {np.median(measured):.0f} mm where the AprilTags put it at "
            f"{np.median(predicted):.0f} mm (×{ratio:.2g}): the depth is in other units — check the depth scale "
            "(camera.json \"depth_scale\", metres per depth unit: 0.001 for millimetres); the previous calibration "
            "stays in force"
        )


def fit_depth_correction(depth_mm: np.ndarray, T_camera_world, K, distortion, extent_x, extent_y) -> DepthCorrection:
    """The correction that maps the measured bare-board depth onto the depth the extrinsic predicts.

    Raises CalibrationError when the depth has no data on the board, is in other units, or disagrees with the
    extrinsic by more than ``MAX_MISALIGNMENT_DEG``, ``MAX_OFFSET_MM`` or a bend of ``MAX_BEND_MM`` — a sign of
    wrong intrinsics or tags that are not where the board layout says rather than of a depth error.
    """
    pixels, predicted = board_pixels(T_camera_world, K, distortion, depth_mm.shape, extent_x, extent_y)
    measured = depth_mm[pixels[:, 1].astype(int), pixels[:, 0].astype(int)].astype(np.float64)
    valid = measured > 0
    if valid.sum() < MIN_BOARD_SAMPLES:
        raise CalibrationError(
            f"the depth image has data at only {int(valid.sum())} board points; check that the depth stream "
            "works and the board is in view, then calibrate again; the previous calibration stays in force"
        )
    m, p = measured[valid], predicted[valid]
    _units_check(m, p)
    rays = undistort_pixels(pixels[valid], K, distortion)
    coefficients, residual, keep = _robust_fit(_design(m, rays), p - m)
    tx, ty, cxx, cyy, cxy, offset = (float(c) for c in coefficients)
    correction = DepthCorrection(1.0, offset, (tx, ty), (cxx, cyy, cxy), float(np.sqrt(np.mean(residual[keep] ** 2))),
                                 int(keep.sum()))
    _check_plausible(correction, m[keep], rays[keep], residual[keep])
    return correction


def _check_plausible(correction: DepthCorrection, measured: np.ndarray, rays: np.ndarray, residual) -> None:
    about_x, about_y = correction.misalignment_deg
    tilt = math.hypot(about_x, about_y)
    x, y = rays[:, 0], rays[:, 1]
    cxx, cyy, cxy = correction.curvature
    bend = measured * (cxx * x * x + cyy * y * y + cxy * x * y)
    bend_mm = float(np.percentile(bend, 99) - np.percentile(bend, 1))
    spread = 1.4826 * float(np.median(np.abs(residual - np.median(residual))))
    problems = []
    if tilt > MAX_MISALIGNMENT_DEG:
        problems.append(f"tilted {tilt:.1f}° (a RealSense is within {MAX_MISALIGNMENT_DEG:.0f}°)")
    if abs(correction.offset_mm) > MAX_OFFSET_MM:
        problems.append(f"shifted {correction.offset_mm:+.0f} mm (within ±{MAX_OFFSET_MM:.0f} mm expected)")
    if bend_mm > MAX_BEND_MM:
        problems.append(f"bent by {bend_mm:.0f} mm over the board (within {MAX_BEND_MM:.0f} mm expected)")
    if spread > MAX_FLATNESS_MM:
        problems.append(f"not flat after correction ({spread:.1f} mm spread; within {MAX_FLATNESS_MM:.0f} mm "
                        "expected)")
    if problems:
        raise CalibrationError(
            "the measured depth disagrees with the tag-based extrinsic: the board in depth is " + ", ".join(problems)
            + "; check the camera intrinsics (K) and that the tags are where the board layout says, then calibrate "
            "again; the previous calibration stays in force"
        )
