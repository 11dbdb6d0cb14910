"""Sampled stations measured as the real frames were (``armlab.vision.look_measurement``), against the real
frames' ranges in ``resources/sim/station_looks.json``: what ``tests/sim/test_station_look.py`` asserts and
``benchmarks/station_look.py`` prints.

A station drawn by ``seed`` is rendered twice by ``simulated_frame`` (camera pose and noise by the same seed):
the bare board (its calibration, board, table, light and depth), and one large block of each colour
(``SHOWCASE``; faces located from the renderer's ground truth: their colours, shading, sides and the depth along
their edges). A statistic agrees when it lies within the real frames' range (min … max) widened by its stated
tolerance (``TOLERANCES``; units as the statistic's).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armlab.board import DEFAULT_BOARD
from armlab.hardware.sim.frames import simulated_frame
from armlab.hardware.sim.objects import COLORS, SimObject, default_dims
from armlab.hardware.sim.render import LABEL_OBJECT, CameraModel
from armlab.hardware.sim.station_look import StationLook
from armlab.vision.calibration import Calibration, calibrate
from armlab.vision.color_balance import frame_balance
from armlab.vision.face_statistics import TopFace
from armlab.vision.look_measurement import FrameLook, frame_look, frame_row

TOLERANCES = {
    "board.cell_bgr": 3.0,  # levels: the light is scaled to a median of 1 over the whole grid, not the cells seen
    "board.cell_spread": 1.0,  # levels
    "board.line_bgr": 3.0,  # levels: the texture's own blur lifts the lines' darkest a little
    "board.line_width_mm": 0.2,  # the texture's and the camera's blur widen a thin line's dip (2.6 mm reads 2.7)
    "board.mottle": 0.005,
    "board.mottle_correlation_px": 15.0,  # slow variation: a frame holds few of its blobs, so one frame's reading
    # scatters by σ ≈ 7 px about the look's (24 sampled stations)
    "table.bgr": 3.0,  # levels
    "table.grain": 0.05,  # the light across the band adds to the grain
    "table.grain_correlation_px": 30.0,  # likewise, over two narrow bands beside the board: σ ≈ 16 px
    "table.z_mm": 1.0,
    "lighting.gradient": 0.03,  # the mottle the fit cannot tell from light
    "lighting.vignette": 0.05,
    "lighting.color_noise": 0.1,  # levels: the renderer's light and shading are rounded to whole levels too
    "lighting.balance_gains": 0.02,
    "depth.noise_mm": 0.1,  # noise grows with the square of the distance: simulated cameras stand 950–1020 mm
    # from the board, the real ones 973–999 mm
    "depth.noise_correlation_px": 0.3,
    "depth.hole_fraction": 0.0005,
    "depth.tilt_deg": 0.3,  # the registration toward the image centre tilts the simulated camera's board (its
    # camera is tilted 8–15°) by up to ~0.2° more
    "depth.offset_mm": 1.5,
    "depth.registration_share": 0.002,  # fitted to ~40 edges of six blocks: ±0.1 % of the distance
    "depth.edge_ramp_px": 1.0,  # median of 18 scans across six blocks' edges
    "depth.edge_holes_px": 0.05,
    "faces.spread": 0.003,  # six faces' median
    "faces.texture_correlation_px": 0.15,
    "faces.highlight": 0.015,  # six faces' median of a 98th percentile over ~300 pixels each
    "faces.side_ratio": 0.05,  # the sides of two to four blocks show
}
FACE_COLOUR_TOLERANCE = (2.0, 0.04)
"""Levels and share of the value a face's locally balanced colour may lie beyond the real faces' box: its
shading (σ 2–3 %) and the light fit's error where it stands (~2 %) move its median."""
EDGE_STATISTICS = ("registration_share", "edge_ramp_px", "edge_holes_px")
"""The depth statistics measured along the blocks' edges (the others on the bare board)."""
SHOWCASE = tuple(
    SimObject(i + 1, "cube", color, "large", x, 300.0 if i % 2 else 180.0, 0.0, 0.25 * i, default_dims("cube"))
    for i, (color, x) in enumerate(zip(COLORS, (-330.0, -200.0, -70.0, 70.0, 200.0, 330.0), strict=True)))
"""One large block of each colour across the board, each turned differently."""


@dataclass(frozen=True)
class StationMeasurement:
    """One sampled station: its look, the calibration of its bare board, the statistics row (``frame_row``
    format: board, table, light and depth from the bare board, the depth along edges and the faces from the
    blocks) and the blocks' frame's measurements (their faces)."""

    look: StationLook
    calibration: Calibration
    row: dict
    blocks: FrameLook


def rendered_top_faces(result) -> list[TopFace]:
    """The top faces of a render's blocks (ground truth): the pixel of each top's centre."""
    model = CameraModel(K=result.K, distortion=result.distortion, T_world_camera=result.T_world_camera)
    faces = []
    for obj in result.objects:
        (u, v), = model.project([[obj.x, obj.y, obj.dims[2]]])[0]
        if result.labels[int(round(v)), int(round(u))] != LABEL_OBJECT + obj.id:
            raise AssertionError(f"the top of block {obj.id} is not in view at ({u:.0f}, {v:.0f})")
        faces.append(TopFace(float(u), float(v), obj.color, obj.dims[0], True))
    return faces


def measure_station(seed: int, detector=None) -> StationMeasurement:
    """Render and measure the station ``StationLook.sample(seed)`` (module docstring)."""
    look = StationLook.sample(seed)
    bare, _ = simulated_frame(camera_seed=seed, seed=seed, look=look)
    blocks, result = simulated_frame(list(SHOWCASE), camera_seed=seed, seed=seed, look=look)
    calibration = calibrate(bare, detector=detector)
    bare_look = frame_look("bare", bare, calibration, DEFAULT_BOARD, frame_balance(bare, calibration, DEFAULT_BOARD))
    blocks_look = frame_look("blocks", blocks, calibration, DEFAULT_BOARD,
                             frame_balance(blocks, calibration, DEFAULT_BOARD), rendered_top_faces(result))
    row, edges = frame_row(bare_look), frame_row(blocks_look)
    row["depth"] = {**row["depth"], **{k: edges["depth"][k] for k in EDGE_STATISTICS}}
    row["faces"] = edges["faces"]
    return StationMeasurement(look, calibration, row, blocks_look)


def value(row: dict, key: str):
    """The statistic ``group.name`` of a row."""
    group, name = key.split(".")
    return row[group][name]


def disagreements(row: dict, ranges: dict, keys=TOLERANCES) -> list[str]:
    """The statistics ``keys`` of a row beyond the real ``ranges`` widened by their tolerance, described."""
    problems = []
    for key in keys:
        tolerance, real = TOLERANCES[key], ranges[key]
        low, high, seen = (np.atleast_1d(np.asarray(v, float)) for v in (real["min"], real["max"], value(row, key)))
        if np.any(seen < low - tolerance) or np.any(seen > high + tolerance):
            problems.append(f"{key} {seen.round(4).tolist()} outside {low.round(4).tolist()} … "
                            f"{high.round(4).tolist()} ± {tolerance}")
    return problems


def face_colour_disagreements(blocks: FrameLook, block_colors: dict) -> list[str]:
    """The faces whose locally balanced colour lies beyond the real faces' box for its colour (widened by
    ``FACE_COLOUR_TOLERANCE``), described."""
    levels, share = FACE_COLOUR_TOLERANCE
    problems = []
    for face in blocks.faces:
        real = block_colors[face.color]
        seen = np.asarray(face.local_bgr)
        slack = levels + share * seen
        if np.any(seen < np.asarray(real["min"]) - slack) or np.any(seen > np.asarray(real["max"]) + slack):
            problems.append(f"{face.color} face {seen.round(1).tolist()} outside {real['min']} … {real['max']}")
    return problems
