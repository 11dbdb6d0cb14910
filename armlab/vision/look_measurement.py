"""A frame's look, measured: its board, light and depth (``look_statistics``) and its blocks' top faces
(``face_statistics``), and the station-looks document made of many frames (``resources/sim/station_looks.json``,
which ``tools/measure_station_looks.py`` writes from real frames and the simulator draws stations from).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from armlab.hardware.frame_folder import load_frame
from armlab.vision.calibration import Calibration, calibrate
from armlab.vision.color_balance import Balance, frame_balance
from armlab.vision.face_statistics import BoardSurface, FaceLook, face_looks, labelled_faces, registration_share
from armlab.vision.look_statistics import (
    DepthNoise,
    Lighting,
    LineProfile,
    Surroundings,
    board_view,
    color_noise,
    depth_noise,
    grey,
    lighting,
    line_profile,
    robust_sigma,
    surroundings,
)
from armlab.vision.truth import TRUTH_FILE, load_truth

LOOKS_FORMAT = "armlab-station-looks"
LOOKS_VERSION = 1
LOOKS_PATH = Path(__file__).resolve().parents[2] / "resources" / "sim" / "station_looks.json"
"""The measured looks the simulator draws stations from."""


@dataclass(frozen=True)
class FrameLook:
    """Everything measured on one frame (see the module docstring); faces in ``faces``, with the lag (px) at
    which their brightness variation correlates ½."""

    name: str
    cell_bgr: tuple[float, float, float]
    cell_spread: float
    line: LineProfile
    lighting: Lighting
    color_noise: float
    balance_gains: tuple[float, float, float]
    table: Surroundings
    depth: DepthNoise
    faces: tuple[FaceLook, ...]
    face_texture_correlation_px: float | None

    def face_median(self, field: str) -> float | None:
        """The median over this frame's faces of one ``FaceLook`` field (None where none measured it)."""
        values = [getattr(f, field) for f in self.faces if getattr(f, field) is not None]
        return float(np.median(values)) if values else None

    @property
    def registration_share(self) -> float | None:
        """The depth's registration toward the principal point as a share of the distance from it, fitted to the
        edges of every face standing alone (None where too few show it)."""
        return registration_share([s for f in self.faces for s in f.edge_shifts])


def frame_look(name: str, frame, calibration: Calibration, layout, balance: Balance, faces=()) -> FrameLook:
    """Measure one frame under its calibration and balance (``color_balance.frame_balance``) on ``layout``."""
    view = board_view(frame, calibration, layout)
    cells = view.color[view.cells]
    board = BoardSurface(tuple(float(c) for c in np.median(cells, axis=0)), lighting(view))
    looks, texture_correlation = face_looks(view, balance, board, faces)
    return FrameLook(name, board.cell_bgr, robust_sigma(grey(cells)), line_profile(view), board.light,
                     color_noise(view), tuple(float(g) for g in balance.gains), surroundings(view), depth_noise(view),
                     tuple(looks), texture_correlation)



def _rounded(value, digits: int = 4):
    if isinstance(value, dict):
        return {k: _rounded(v, digits) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_rounded(v, digits) for v in value]
    if isinstance(value, float):
        return round(value, digits) if math.isfinite(value) else None
    return value


def frame_row(look: FrameLook) -> dict:
    """The JSON row of one frame's measurements (faces summarised by their medians)."""
    return _rounded({
        "name": look.name,
        "board": {"cell_bgr": list(look.cell_bgr), "cell_spread": look.cell_spread, "line_bgr": list(look.line.bgr),
                  "line_width_mm": look.line.width_mm, "line_segments": look.line.segments,
                  "mottle": look.lighting.mottle, "mottle_correlation_px": look.lighting.mottle_correlation_px},
        "table": {"bgr": list(look.table.bgr), "grain": look.table.grain,
                  "grain_correlation_px": look.table.grain_correlation_px, "z_mm": look.table.z_mm},
        "lighting": {"level": look.lighting.level, "gradient": list(look.lighting.gradient),
                     "vignette": look.lighting.vignette, "color_noise": look.color_noise,
                     "balance_gains": list(look.balance_gains)},
        "depth": {"noise_mm": look.depth.sigma_mm, "noise_correlation_px": look.depth.correlation_px,
                  "board_distance_mm": look.depth.distance_mm, "hole_fraction": look.depth.hole_fraction,
                  "tilt_deg": list(look.depth.tilt_deg), "offset_mm": look.depth.offset_mm,
                  "registration_share": look.registration_share, "edge_ramp_px": look.face_median("edge_ramp_px"),
                  "edge_holes_px": look.face_median("edge_holes_px")},
        "faces": {"count": len(look.faces), "spread": look.face_median("spread"),
                  "texture_correlation_px": look.face_texture_correlation_px,
                  "highlight": look.face_median("highlight"), "side_ratio": look.face_median("side_ratio")},
    })


def face_row(frame_name: str, face: FaceLook) -> dict:
    return _rounded({"frame": frame_name, **asdict(face)})


def _leaves(row: dict, prefix: str = "") -> dict[str, object]:
    """A nested row flattened to ``group.key`` → value."""
    out = {}
    for key, value in row.items():
        if isinstance(value, dict):
            out.update(_leaves(value, f"{prefix}{key}."))
        elif key != "name":
            out[f"{prefix}{key}"] = value
    return out


def ranges(rows: list[dict]) -> dict[str, dict]:
    """``group.key`` → {min, max, mean, spread (σ over frames), frames} over the frames that measured it
    (numbers and lists of numbers, elementwise)."""
    flat = [_leaves(r) for r in rows]
    summary = {}
    for key in flat[0] if flat else ():
        values = [f[key] for f in flat if f.get(key) is not None]
        if not values:
            continue
        array = np.asarray(values, np.float64)
        if not np.all(np.isfinite(array)):
            array = array[np.all(np.isfinite(array.reshape(len(array), -1)), axis=1)]
        summary[key] = _rounded({"min": array.min(axis=0).tolist(), "max": array.max(axis=0).tolist(),
                                 "mean": array.mean(axis=0).tolist(), "spread": array.std(axis=0).tolist(),
                                 "frames": int(len(array))})
    return summary


def color_distributions(faces: list[dict]) -> dict[str, dict]:
    """Per block colour, over every face measured: the mean and covariance of the locally balanced BGR medians
    (``FaceLook.local_bgr``), their elementwise min and max, the white-balanced and raw means and the
    white-balanced min and max, the median spread and highlight within a face, and the count."""
    out = {}
    for name in sorted({f["color"] for f in faces}):
        rows = [f for f in faces if f["color"] == name]
        local = np.array([f["local_bgr"] for f in rows], np.float64)
        balanced = np.array([f["balanced_bgr"] for f in rows], np.float64)
        covariance = np.cov(local.T) if len(rows) > 1 else np.zeros((3, 3))
        out[name] = _rounded({
            "mean": local.mean(axis=0).tolist(), "covariance": covariance.tolist(),
            "min": local.min(axis=0).tolist(), "max": local.max(axis=0).tolist(),
            "balanced_mean": balanced.mean(axis=0).tolist(), "balanced_min": balanced.min(axis=0).tolist(),
            "balanced_max": balanced.max(axis=0).tolist(),
            "raw_mean": np.mean([f["raw_bgr"] for f in rows], axis=0).tolist(),
            "spread": float(np.median([f["spread"] for f in rows])),
            "highlight": float(np.median([f["highlight"] for f in rows])), "faces": len(rows),
        }, 3)
    return out


def measure_folder(folder: Path, layout, detector=None) -> FrameLook:
    """Measure a real frame folder: calibrated (``calibration.calibrate``, with ``detector`` if given), balanced
    by its board, its labelled faces (``truth.json``) where it has them. Raises what loading and calibrating
    raise."""
    frame = load_frame(folder)
    calibration = calibrate(frame, layout, detector=detector)
    faces = labelled_faces(load_truth(folder)) if (folder / TRUTH_FILE).exists() else []
    return frame_look(folder.name, frame, calibration, layout, frame_balance(frame, calibration, layout), faces)
