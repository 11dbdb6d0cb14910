"""The calibration report: the answers the lab handout asks for, as JSON and PNG images.

- the extrinsic matrix of both methods (PnP and rigid transform) with their errors, the depth-correction
  function and the depth's misalignment it fitted, how flat the corrected board reads, the (u, v, d) → (x, y, z)
  equations with the numbers filled in, and the homography;
- ``grid.png``: the grid corners the calibration projects (red) over the ones seen in the image (green);
- ``error_map.png``: the world-point error (mm) at every grid corner seen, as a heat map over the board in the
  bird's-eye view (as the report's Fig. 2).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from armlab.files import write_bytes_atomic
from armlab.json_output import finite_or_none, json_text
from armlab.vision.calibration import Calibration, calibration_to_dict, depth_correction_to_dict, locate_grid
from armlab.vision.camera_model import sample_depth
from armlab.vision.grid import GridCorners
from armlab.vision.heightmap import world_maps

HEAT_MAP_MAX_MM = 10.0
BARE_BOARD_MM = 8.0
"""Pixels reading within this of the board (mm) are its bare surface (the labels' threshold for a piece)."""
CELL_MM = 25.0
"""Board squares (mm) whose median height is the board's reading there: a small block's face."""
MIN_CELL_SHARE = 0.6
"""Share of a square's pixels that must be bare board for its median to count."""


@dataclass(frozen=True)
class BoardFlatness:
    """How flat the corrected depth puts the bare board (mm): the 95th percentile of |z| over 25 mm squares
    (what a block's face averages) and over single pixels (which adds the sensor's own noise), and the squares
    measured."""

    cell_p95_mm: float
    pixel_p95_mm: float
    cells: int


def board_flatness(frame, cal: Calibration, board) -> BoardFlatness:
    """The corrected height of the visible bare board in ``frame`` under ``cal`` (NaN when none is seen)."""
    maps = world_maps(cal)
    depth = frame.depth_mm()
    x, y, z = (maps.A[i] * depth + maps.B[i] for i in range(3))
    (x0, x1), (y0, y1) = board.extent_x, board.extent_y
    bare = (depth > 0) & (np.abs(z) < BARE_BOARD_MM) & (x >= x0) & (x < x1) & (y >= y0) & (y < y1)
    for fixture in board.fixtures:
        bare &= ~fixture.covers(x, y, z)
    if not bare.any():
        return BoardFlatness(float("nan"), float("nan"), 0)
    columns = int(np.ceil((x1 - x0) / CELL_MM))
    cell = (np.floor((y[bare] - y0) / CELL_MM) * columns + np.floor((x[bare] - x0) / CELL_MM)).astype(np.int64)
    heights = z[bare]
    order = np.argsort(cell, kind="stable")
    cell, heights = cell[order], heights[order]
    starts = np.flatnonzero(np.r_[True, np.diff(cell) > 0])
    counts = np.diff(np.r_[starts, len(cell)])
    full = counts >= MIN_CELL_SHARE * np.median(counts)
    medians = np.array([np.median(heights[s : s + n]) for s, n, ok in zip(starts, counts, full, strict=True) if ok])
    return BoardFlatness(float(np.percentile(np.abs(medians), 95)), float(np.percentile(np.abs(heights), 95)),
                         int(len(medians)))


@dataclass(frozen=True)
class GridErrors:
    """Grid corners seen, with their reprojection error (px) and world-point error (mm) under a calibration."""

    corners: GridCorners
    world_error_mm: np.ndarray

    @property
    def rms_px(self) -> float:
        return self.corners.rms_px

    @property
    def rms_mm(self) -> float:
        """NaN when no corner has a world-point error (none seen, or none with depth)."""
        measured = self.world_error_mm[np.isfinite(self.world_error_mm)]
        return float(np.sqrt(np.mean(measured**2))) if len(measured) else float("nan")

    @property
    def max_mm(self) -> float | None:
        """The largest world-point error (mm), None when there is none."""
        measured = self.world_error_mm[np.isfinite(self.world_error_mm)]
        return float(measured.max()) if len(measured) else None


def grid_errors(frame, cal: Calibration, board) -> GridErrors:
    """Every visible grid corner: where the image shows it vs where ``cal`` puts it, in px and in mm."""
    gray = cv2.cvtColor(frame.color, cv2.COLOR_BGR2GRAY)
    depth = frame.depth_mm()
    corners = locate_grid(gray, depth, cal.T_camera_world, cal.K, cal.distortion, board, cal.depth)
    measured_depth = np.array([sample_depth(depth, p) for p in corners.measured])
    world = cal.pixel_to_world(corners.measured, measured_depth)
    return GridErrors(corners, np.linalg.norm(world - corners.world, axis=1))


def equations(cal: Calibration) -> dict[str, str]:
    """The (u, v, d) → (x, y, z) chain with this calibration's numbers."""
    K, E = cal.K, cal.T_camera_world
    Einv = cal.T_world_camera
    fmt = "[" + "; ".join(" ".join(f"{v:+.4f}" for v in row) for row in Einv) + "]"
    lens = "(after removing lens distortion D = " + ", ".join(f"{v:+.5f}" for v in cal.distortion) + ")"
    return {
        "normalise": f"x_n = (u - {K[0, 2]:.2f}) / {K[0, 0]:.2f}, y_n = (v - {K[1, 2]:.2f}) / {K[1, 1]:.2f} {lens}",
        "depth": depth_correction_to_dict(cal.depth)["function"].replace("d_corrected", "d'").replace("d_measured",
                                                                                                         "d"),
        "depth_misalignment": cal.depth.describe(),
        "camera_point": "[X_c, Y_c, Z_c] = d' * [x_n, y_n, 1]",
        "world_point": f"[x, y, z, 1]^T = E^-1 [X_c, Y_c, Z_c, 1]^T with E^-1 = {fmt}",
        "inverse": "[X_c, Y_c, Z_c, 1]^T = E [x, y, z, 1]^T; [u, v, 1]^T = K [X_c, Y_c, Z_c]^T / Z_c (plus distortion)",
        "extrinsic_E": "[" + "; ".join(" ".join(f"{v:+.4f}" for v in row) for row in E) + "]",
    }


def grid_overlay(frame, errors: GridErrors) -> np.ndarray:
    """The colour image with projected (red circles) and measured (green crosses) grid corners."""
    out = frame.color.copy()
    for p in errors.corners.predicted:
        cv2.circle(out, (int(round(p[0])), int(round(p[1]))), 5, (0, 0, 255), 1, cv2.LINE_AA)
    for p in errors.corners.measured:
        cv2.drawMarker(out, (int(round(p[0])), int(round(p[1]))), (0, 200, 0), cv2.MARKER_CROSS, 8, 1)
    cv2.putText(out, f"grid RMS {errors.rms_px:.2f} px, {errors.rms_mm:.2f} mm ({len(errors.world_error_mm)} corners)",
                (20, 30), cv2.FONT_HERSHEY_SIMPLEX, 0.8, (0, 0, 255), 2, cv2.LINE_AA)
    return out


def error_heat_map(cal: Calibration, errors: GridErrors, board) -> np.ndarray:
    """A bird's-eye heat map of the world-point error at the grid corners (blue 0 mm … red ≥ 10 mm)."""
    view = cal.birdseye
    w, h = view.size
    image = np.full((h, w, 3), 40, np.uint8)
    pitch = board.grid_pitch * view.px_per_mm
    for point, error in zip(errors.corners.world, errors.world_error_mm, strict=True):
        if not np.isfinite(error):
            continue
        u, v, _ = view.world_to_view @ np.array([point[0], point[1], 1.0])
        level = np.uint8(min(255, 255 * error / HEAT_MAP_MAX_MM))
        bgr = cv2.applyColorMap(np.array([[level]], np.uint8), cv2.COLORMAP_JET)[0, 0]
        half = int(pitch / 2)
        top_left = (int(u) - half, int(v) - half)
        bottom_right = (int(u) + half, int(v) + half)
        cv2.rectangle(image, top_left, bottom_right, tuple(int(c) for c in bgr), -1)
    bar = cv2.applyColorMap(np.linspace(0, 255, w - 200).astype(np.uint8)[None].repeat(20, 0), cv2.COLORMAP_JET)
    image[h - 40 : h - 20, 100 : w - 100] = bar
    cv2.putText(image, "0 mm", (40, h - 24), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 255), 1, cv2.LINE_AA)
    cv2.putText(image, f"{HEAT_MAP_MAX_MM:.0f} mm", (w - 90, h - 24), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 255),
                1, cv2.LINE_AA)
    cv2.putText(image, f"world-point error at the grid corners, RMS {errors.rms_mm:.2f} mm", (20, 30),
                cv2.FONT_HERSHEY_SIMPLEX, 0.8, (255, 255, 255), 2, cv2.LINE_AA)
    return image


def _flatness_record(flat: BoardFlatness) -> dict:
    return {"p95_abs_z_mm_25mm_squares": finite_or_none(flat.cell_p95_mm),
            "p95_abs_z_mm_pixels": finite_or_none(flat.pixel_p95_mm), "squares": flat.cells}


def write_report(folder, frame, cal: Calibration, board, alternatives: dict[str, Calibration]) -> dict:
    """Write ``report.json``, ``grid.png`` and ``error_map.png`` into ``folder``; returns the JSON document.

    ``alternatives`` are calibrations of the same frame by other methods, compared in the report.
    """
    folder = Path(folder)
    errors = grid_errors(frame, cal, board)
    document = {
        "format": "armlab-calibration-report",
        "version": 1,
        "calibration": calibration_to_dict(cal),
        "equations": equations(cal),
        "board_flatness": _flatness_record(board_flatness(frame, cal, board)),
        "grid_validation": {"corners": int(len(errors.world_error_mm)), "rms_px": finite_or_none(errors.rms_px),
                            "rms_mm": finite_or_none(errors.rms_mm), "max_mm": errors.max_mm},
        "methods": {
            name: {"extrinsic": other.T_camera_world.tolist(), "reprojection_error_px": other.reprojection_error_px,
                   "world_error_mm": other.world_error_mm,
                   "grid_rms_mm": finite_or_none(grid_errors(frame, other, board).rms_mm)}
            for name, other in alternatives.items()
        },
        "images": {"grid": "grid.png", "error_map": "error_map.png"},
    }
    text = json_text(document)
    images = {"grid.png": grid_overlay(frame, errors), "error_map.png": error_heat_map(cal, errors, board)}
    for name, image in images.items():
        _, png = cv2.imencode(".png", image)
        write_bytes_atomic(folder / name, png.tobytes())
    write_bytes_atomic(folder / "report.json", text.encode())
    return document
