"""The camera calibration record: intrinsics, extrinsic, depth correction and bird's-eye view, with the
pixel ↔ world maps they define, computed from one RGB-D frame of the board and kept as JSON (mm, rad).

(u, v, d) → (x, y, z): undistort (u, v) to the normalised ray (xₙ, yₙ); correct the depth for the depth stream's
misalignment, d' = d·(1 + tilt·(xₙ, yₙ) + curvature) + offset (``depth_correction``); the camera-frame point is
P_c = d'·(xₙ, yₙ, 1); the world point is P_w = T_world_camera · P_c = E⁻¹ · P_c, linear in the measured depth:
P_w = A·d + B per pixel (``Calibration.depth_lines``, what the per-pixel maps of ``heightmap`` hold). World →
pixel is the reverse: P_c = E·P_w, then project with K and the lens distortion (``camera_model``). A bird's-eye
pixel goes back through H⁻¹ to the undistorted image, then through the lens distortion to the raw pixel where
the depth is read.
"""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from armlab import json_values
from armlab.board import DEFAULT_BOARD, BoardLayout
from armlab.camera_intrinsics import MAX_IMAGE_SIDE, check_intrinsics
from armlab.errors import BadFileError, CalibrationError
from armlab.file_reading import MB, parse_json, read_limited
from armlab.files import write_json_atomic
from armlab.json_output import finite_or_none
from armlab.kinematics.transforms import invert
from armlab.vision.apriltags import TagDetector
from armlab.vision.camera_model import (
    WorldRays,
    distort_normalised,
    project_world,
    sample_depth,
    undistort_pixels,
    world_rays,
)
from armlab.vision.depth_correction import (
    DepthCorrection,
    check_depth_correction,
    fit_depth_correction,
)
from armlab.vision.extrinsics import refine_with_points, solve_pnp, solve_rigid
from armlab.vision.grid import GridCorners, find_grid_corners, visible_grid_points
from armlab.vision.homography import BirdsEyeView, birdseye_view

CALIBRATION_FORMAT = "armlab-calibration"
CALIBRATION_VERSION = 2
CALIBRATION_VERSIONS = (1, 2)
"""Versions read: 1 corrected depth by a scale and an offset only."""
METHODS = ("pnp", "rigid")
RECORD_METHODS = ("pnp", "pnp+grid", "rigid")
"""Methods a record names: PnP refined with the grid corners is ``pnp+grid``."""
MIN_GRID_CORNERS = 20
MAX_TAG_REPROJECTION_PX = 3.0
"""Largest RMS reprojection error of the tag points PnP accepts: beyond it the tags do not fit the layout."""
MAX_RIGID_ERROR_MM = 15.0
"""Largest RMS world-point error of the rigid fit accepted."""
GRID_BOARD_TOLERANCE_MM = 15.0
"""How far from the board (corrected depth, mm) a grid corner's depth may read and still show the bare board."""
ROTATION_TOLERANCE = 1e-6
"""How far a record's extrinsic rotation may be from orthonormal (R·Rᵀ − I, elementwise)."""
MAX_RECORD_BYTES = MB
"""Largest calibration file read (a record is about 3 kB)."""
MAX_HOMOGRAPHY_CONDITION = 1e10
"""Largest condition number of a bird's-eye homography (a calibrated camera's: about 10³); beyond it is singular."""


@dataclass(frozen=True)
class Calibration:
    """Everything needed to turn camera pixels and depth into world coordinates and back."""

    K: np.ndarray
    distortion: np.ndarray
    width: int
    height: int
    T_camera_world: np.ndarray
    depth: DepthCorrection = field(default_factory=DepthCorrection)
    birdseye: BirdsEyeView | None = None
    method: str = "pnp"
    tags_used: tuple[int, ...] = ()
    tags_rejected: tuple[int, ...] = ()
    reprojection_error_px: float = 0.0
    world_error_mm: float = 0.0
    grid_rms_px: float = float("nan")
    """NaN when no grid corner was held out to measure it (``null`` in the record)."""
    grid_corners: int = 0
    created: str = ""
    board: str = DEFAULT_BOARD.name

    @property
    def T_world_camera(self) -> np.ndarray:
        return invert(self.T_camera_world)

    def rays(self, pixels) -> WorldRays:
        """The world rays of raw pixels (N×2)."""
        return world_rays(pixels, self.T_camera_world, self.K, self.distortion)

    def depth_lines(self, rays: WorldRays) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) (N×3 each, mm per mm and mm): the world point of a measured depth d (mm, > 0) along each ray is
        A·d + B, the depth correction applied: C + (gain·d + offset)·D."""
        A = self.depth.gain(rays.normalised)[:, None] * rays.directions
        B = rays.centre + self.depth.offset_mm * rays.directions
        return A, B

    def pixel_to_world(self, pixels, depth_mm) -> np.ndarray:
        """World points (N×3, mm) of raw pixels (N×2) with their measured depths (N,, mm); NaN where there is no
        depth (0) or the corrected depth is not in front of the camera."""
        rays = self.rays(pixels)
        A, B = self.depth_lines(rays)
        depth = np.asarray(depth_mm, dtype=np.float64).reshape(-1)
        world = A * depth[:, None] + B
        world[self.depth.apply(depth, rays.normalised) <= 0] = np.nan
        return world

    def world_to_pixel(self, points) -> np.ndarray:
        """Raw pixels (N×2) of world points (N×3, mm)."""
        return project_world(points, self.T_camera_world, self.K, self.distortion)

    def camera_depth(self, points) -> np.ndarray:
        """Depths (N,, mm along the optical axis) of world points (N×3, mm)."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        return pts @ self.T_camera_world[2, :3] + self.T_camera_world[2, 3]

    def birdseye_to_pixel(self, view_pixels) -> np.ndarray:
        """Raw camera pixels (N×2) of bird's-eye pixels (N×2)."""
        undistorted = self.birdseye.view_to_image(view_pixels)
        normalised = undistort_pixels(undistorted, self.K, None)
        return distort_normalised(normalised, self.K, self.distortion)

    def world_at_pixel(self, depth_mm_image: np.ndarray, pixel, radius: int = 2) -> np.ndarray | None:
        """World point (3,) under one raw pixel using the median depth around it, or None without depth."""
        d = sample_depth(depth_mm_image, pixel, radius)
        if d <= 0:
            return None
        return self.pixel_to_world([pixel], [d])[0]


def locate_grid(gray, depth_mm, T_camera_world, K, distortion, board: BoardLayout,
                correction: DepthCorrection | None = None) -> GridCorners:
    """The board's grid corners found in a grey image near where the camera pose projects them.

    With a depth correction, corners whose corrected depth does not show the bare board (a block, the arm) are
    skipped.
    """
    world = visible_grid_points(board)
    predicted = project_world(world, T_camera_world, K, distortion)
    board_ok = None
    if correction is not None and depth_mm is not None and np.any(depth_mm > 0):
        rays = world_rays(predicted, T_camera_world, K, distortion)
        expected = rays.depth_on_plane(0.0)
        measured = np.array([sample_depth(depth_mm, p) for p in predicted])
        corrected = correction.apply(measured, rays.normalised)
        board_ok = (measured == 0) | (np.abs(corrected - expected) < GRID_BOARD_TOLERANCE_MM)
    return find_grid_corners(gray, world, predicted, board_ok)


def _check_tags_fit(estimate) -> None:
    """Refuse a pose the tags themselves do not agree on (a tag moved, a wrong layout or K)."""
    if estimate.method == "pnp" and estimate.reprojection_error_px > MAX_TAG_REPROJECTION_PX:
        raise CalibrationError(
            f"the AprilTags {list(estimate.tags_used)} do not fit the board layout: they reproject "
            f"{estimate.reprojection_error_px:.1f} px RMS from where the layout puts them (a good calibration is "
            f"below 1 px); check that every tag is where the layout says (--board) and the camera intrinsics (K); the "
            "previous calibration stays in force"
        )
    if estimate.method == "rigid" and estimate.world_error_mm > MAX_RIGID_ERROR_MM:
        raise CalibrationError(
            f"the AprilTags {list(estimate.tags_used)} do not fit the board layout in depth: the rigid fit leaves "
            f"{estimate.world_error_mm:.0f} mm RMS; check the tags' positions (--board), the depth stream and the "
            "intrinsics; the previous calibration stays in force"
        )


def calibrate(frame, board: BoardLayout = DEFAULT_BOARD, method: str = "pnp", detector: TagDetector | None = None,
              clock_time: str | None = None) -> Calibration:
    """A full calibration from one frame: tags → extrinsic (PnP or rigid) → depth correction → bird's-eye view.

    With PnP the pose is refined with every other grid corner seen on the board (and the depth correction fitted
    again for it); the other half validates it (``grid_rms_px``: how far the grid corners seen lie from where
    the calibration projects them).

    Raises CalibrationError, naming what is wrong (missing tag IDs, tags that do not fit the layout, no depth,
    depth in other units, inconsistent intrinsics); the caller keeps its previous calibration.
    """
    if method not in METHODS:
        raise CalibrationError(f"unknown calibration method {method!r}; use one of {METHODS}")
    try:
        check_intrinsics(frame.K, frame.distortion, frame.width, frame.height)
    except ValueError as error:
        raise CalibrationError(f"the camera's intrinsics cannot be used: {error}; give the camera's factory "
                               "intrinsics (camera.json) and calibrate again; the previous calibration stays in "
                               "force") from None
    depth_mm = frame.depth_mm()
    if not np.any(depth_mm > 0):
        raise CalibrationError(
            "the depth image is empty (all zeros); check the depth stream and calibrate again; the previous "
            "calibration stays in force"
        )
    if detector is None or detector.family != board.tag_family:
        detector = TagDetector(board.tag_family)
    detections = detector.detect(frame.color, ids=board.tag_ids)
    if method == "pnp":
        estimate = solve_pnp(detections, board, frame.K, frame.distortion)
    else:
        estimate = solve_rigid(detections, depth_mm, board, frame.K, frame.distortion)
    _check_tags_fit(estimate)

    def correction_for(pose):
        return fit_depth_correction(depth_mm, pose.T_camera_world, frame.K, frame.distortion, board.extent_x,
                                    board.extent_y)

    correction = correction_for(estimate)
    gray = cv2.cvtColor(frame.color, cv2.COLOR_BGR2GRAY)
    grid = locate_grid(gray, depth_mm, estimate.T_camera_world, frame.K, frame.distortion, board, correction)
    fit = np.arange(len(grid.world)) % 2 == 0
    if method == "pnp" and fit.sum() >= MIN_GRID_CORNERS:
        estimate = refine_with_points(estimate, detections, board, grid.world[fit], grid.measured[fit], frame.K,
                                      frame.distortion)
        correction = correction_for(estimate)
    held_out = GridCorners(grid.world[~fit], project_world(grid.world[~fit], estimate.T_camera_world, frame.K,
                                                           frame.distortion), grid.measured[~fit])
    return Calibration(
        K=np.array(frame.K, dtype=float),
        distortion=np.array(frame.distortion, dtype=float),
        width=frame.width,
        height=frame.height,
        T_camera_world=estimate.T_camera_world,
        depth=correction,
        birdseye=birdseye_view(frame.K, estimate.T_camera_world, size=(frame.width, frame.height)),
        method=estimate.method,
        tags_used=estimate.tags_used,
        tags_rejected=estimate.tags_rejected,
        reprojection_error_px=estimate.reprojection_error_px,
        world_error_mm=estimate.world_error_mm,
        grid_rms_px=held_out.rms_px,
        grid_corners=len(grid.world),
        created=clock_time or dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
        board=board.name,
    )


def calibration_to_dict(cal: Calibration) -> dict:
    """The JSON document of a calibration record (also what ``armlab calibrate`` prints)."""
    view = cal.birdseye
    return {
        "format": CALIBRATION_FORMAT,
        "version": CALIBRATION_VERSION,
        "created": cal.created,
        "method": cal.method,
        "tags_used": list(cal.tags_used),
        "tags_rejected": list(cal.tags_rejected),
        "reprojection_error_px": cal.reprojection_error_px,
        "world_error_mm": cal.world_error_mm,
        "grid_rms_px": finite_or_none(cal.grid_rms_px),
        "grid_corners": cal.grid_corners,
        "width": cal.width,
        "height": cal.height,
        "K": cal.K.tolist(),
        "distortion": cal.distortion.tolist(),
        "extrinsic": cal.T_camera_world.tolist(),
        "board": cal.board,
        "depth_correction": depth_correction_to_dict(cal.depth),
        "homography": None if view is None else view.H.tolist(),
        "birdseye": None if view is None else {"size": list(view.size), "px_per_mm": view.px_per_mm,
                                               "centre_mm": list(view.centre)},
    }


def depth_correction_to_dict(correction: DepthCorrection) -> dict:
    """The record's ``depth_correction``: the fitted terms, the misalignment they mean and the function."""
    about_x, about_y = correction.misalignment_deg
    tx, ty = correction.tilt
    cxx, cyy, cxy = correction.curvature
    return {
        "scale": correction.scale,
        "offset_mm": correction.offset_mm,
        "tilt": list(correction.tilt),
        "curvature": list(correction.curvature),
        "misalignment_deg": {"about_x": about_x, "about_y": about_y},
        "residual_mm": correction.residual_mm,
        "samples": correction.samples,
        "function": (f"d_corrected = d_measured * ({correction.scale:.6f} {tx:+.6f}*xn {ty:+.6f}*yn {cxx:+.6f}*xn^2 "
                     f"{cyy:+.6f}*yn^2 {cxy:+.6f}*xn*yn) {correction.offset_mm:+.3f} mm"),
    }


_REQUIRED = object()


def _value(doc: dict, key: str, default=_REQUIRED, what: str | None = None):
    """``doc[key]``, or ``default`` when absent; ValueError naming it (``what``, else ``key``) if it is required."""
    if key in doc:
        return doc[key]
    if default is _REQUIRED:
        raise ValueError(f"{what or key} is missing")
    return default


def _matrix(value, what: str, rows: int, columns: int) -> np.ndarray:
    """A rows×columns matrix of finite numbers from nested JSON lists."""
    return np.array([json_values.numbers(row, f"{what}[{i}]", columns)
                     for i, row in enumerate(json_values.array(value, what, rows))])


def _tag_ids(value, what: str) -> tuple[int, ...]:
    return tuple(json_values.integer(tag, what) for tag in json_values.array(value, what))


def depth_correction_from_dict(doc: dict) -> DepthCorrection:
    """Inverse of ``depth_correction_to_dict`` (a version-1 record has a scale and offset only), checked by
    ``check_depth_correction``; raises ValueError naming the field that is wrong."""
    json_values.mapping(doc, "the depth correction")

    def number(key, default=_REQUIRED):
        what = f"the depth correction's {key}"
        return json_values.number(_value(doc, key, default, what), what)

    def numbers(key, length):
        return tuple(json_values.numbers(_value(doc, key, [0.0] * length), f"the depth correction's {key}", length))

    samples = json_values.integer(_value(doc, "samples", 0), "the depth correction's samples")
    correction = DepthCorrection(number("scale"), number("offset_mm"), numbers("tilt", 2), numbers("curvature", 3),
                                 number("residual_mm", 0.0), samples)
    check_depth_correction(correction)
    return correction


def extrinsic_from_dict(value) -> np.ndarray:
    """The record's ``extrinsic`` T_camera_world (4×4, mm): a rotation (orthonormal, det +1) and a translation."""
    E = _matrix(value, "extrinsic", 4, 4)
    R = E[:3, :3]
    if not np.array_equal(E[3], [0.0, 0.0, 0.0, 1.0]):
        raise ValueError(f"the extrinsic's last row must be [0, 0, 0, 1], not {E[3].tolist()}")
    if not np.allclose(R @ R.T, np.eye(3), atol=ROTATION_TOLERANCE) or np.linalg.det(R) < 0:
        raise ValueError("the extrinsic's rotation part is not a rotation")
    return E


def birdseye_from_dict(doc: dict) -> BirdsEyeView | None:
    """The record's bird's-eye view (``homography`` and ``birdseye``), or None when it has none: the homography
    finite and non-singular, the view's size whole pixels, its scale positive and its centre finite (mm)."""
    if doc.get("homography") is None:
        return None
    H = _matrix(doc["homography"], "homography", 3, 3)
    condition = np.linalg.cond(H)
    if not condition <= MAX_HOMOGRAPHY_CONDITION:
        raise ValueError(f"the homography is singular: its condition number is {condition:.3g}")
    view = json_values.mapping(_value(doc, "birdseye"), "birdseye")
    size = json_values.array(_value(view, "size", what="birdseye.size"), "birdseye.size", 2)
    width, height = (json_values.integer(side, "birdseye.size", 1, MAX_IMAGE_SIDE) for side in size)
    px_per_mm = json_values.number(_value(view, "px_per_mm", what="birdseye.px_per_mm"), "birdseye.px_per_mm")
    if px_per_mm <= 0:
        raise ValueError(f"birdseye.px_per_mm must be positive, not {px_per_mm:g}")
    centre = json_values.numbers(_value(view, "centre_mm", what="birdseye.centre_mm"), "birdseye.centre_mm", 2)
    return BirdsEyeView(H, (width, height), px_per_mm, tuple(centre))


def calibration_from_dict(doc: dict) -> Calibration:
    """Inverse of ``calibration_to_dict``, every field checked for type, range and finiteness (the intrinsics by
    ``check_intrinsics``) before any is used; raises ValueError naming what is wrong in a malformed document."""
    json_values.mapping(doc, "a calibration record")
    version = doc.get("version")
    if doc.get("format") != CALIBRATION_FORMAT or isinstance(version, bool) or version not in CALIBRATION_VERSIONS:
        raise ValueError(f'expected "format": "{CALIBRATION_FORMAT}", "version": {CALIBRATION_VERSION}')
    width = json_values.integer(_value(doc, "width"), "width", 1, MAX_IMAGE_SIDE)
    height = json_values.integer(_value(doc, "height"), "height", 1, MAX_IMAGE_SIDE)
    K, distortion = check_intrinsics(_matrix(_value(doc, "K"), "K", 3, 3),
                                     json_values.numbers(_value(doc, "distortion"), "distortion"), width, height)
    grid_rms_px = _value(doc, "grid_rms_px", None)
    return Calibration(
        K=K, distortion=distortion, width=width, height=height,
        T_camera_world=extrinsic_from_dict(_value(doc, "extrinsic")),
        depth=depth_correction_from_dict(_value(doc, "depth_correction")),
        birdseye=birdseye_from_dict(doc),
        method=json_values.choice(_value(doc, "method"), RECORD_METHODS, "method"),
        tags_used=_tag_ids(_value(doc, "tags_used"), "tags_used"),
        tags_rejected=_tag_ids(_value(doc, "tags_rejected", []), "tags_rejected"),
        reprojection_error_px=json_values.number(_value(doc, "reprojection_error_px"), "reprojection_error_px", 0),
        world_error_mm=json_values.number(_value(doc, "world_error_mm"), "world_error_mm", 0),
        grid_rms_px=float("nan") if grid_rms_px is None else json_values.number(grid_rms_px, "grid_rms_px", 0),
        grid_corners=json_values.integer(_value(doc, "grid_corners", 0), "grid_corners", 0),
        created=json_values.text(_value(doc, "created", ""), "created"),
        board=json_values.text(_value(doc, "board", DEFAULT_BOARD.name), "board"),
    )


def save_calibration(path: str | Path, cal: Calibration) -> None:
    """Save a calibration record atomically as strict JSON (ArmLabError, nothing written, if a number is not
    finite)."""
    write_json_atomic(Path(path), calibration_to_dict(cal))


def load_calibration(path: str | Path) -> Calibration:
    """Load a calibration record; a missing, unreadable or invalid file raises BadFileError naming it."""
    path = Path(path)
    try:
        return calibration_from_dict(parse_json(read_limited(path, MAX_RECORD_BYTES, "calibration file"),
                                                     finite=False))
    except FileNotFoundError as error:
        raise BadFileError(f"calibration file {path} does not exist; calibrate first") from error
    except (OSError, ValueError) as error:
        raise BadFileError(f"calibration file {path} is not a valid calibration ({error}); it was left untouched "
                           "— calibrate again to replace it") from error
