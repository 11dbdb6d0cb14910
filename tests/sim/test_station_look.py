"""The simulated camera under measured station looks: its frames, measured by the same statistics
(``armlab.vision.look_statistics``), read like the real stations' frames the looks were measured on
(``resources/sim/station_looks.json``); without a look it renders as it always has.

Each sampled station is rendered twice by ``simulated_frame``: the bare board, and one large block of each colour
(faces located from the renderer's ground truth). A statistic passes when it lies within the real frames' range
(min … max) widened by its stated tolerance.
"""

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from armlab.board import DEFAULT_BOARD
from armlab.errors import BadFileError
from armlab.hardware.sim.frames import simulated_frame
from armlab.hardware.sim.render import LABEL_OBJECT, CameraModel, Renderer, lab_camera, lab_extrinsic
from armlab.hardware.sim.station_look import StationLook, load_looks
from armlab.hardware.sim.world import COLORS, SimObject, World, default_dims
from armlab.kinematics.geometry import SLEEP
from armlab.kinematics.transforms import invert
from armlab.vision.apriltags import TagDetector
from armlab.vision.calibration import calibrate
from armlab.vision.color_balance import frame_balance
from armlab.vision.face_statistics import TopFace
from armlab.vision.look_measurement import color_distributions, face_row, frame_look, frame_row, measure_folder

CORPUS = Path(__file__).resolve().parents[2].parent / "shared" / "real"
SEEDS = (0, 1, 2, 3)
LOOKS = load_looks()
BOARD_TOLERANCES = {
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
}
DEPTH_TOLERANCES = {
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
}
FACE_TOLERANCES = {
    "faces.spread": 0.003,  # six faces' median
    "faces.texture_correlation_px": 0.15,
    "faces.highlight": 0.015,  # six faces' median of a 98th percentile over ~300 pixels each
    "faces.side_ratio": 0.05,  # the sides of two to four blocks show
}
FACE_COLOUR_TOLERANCE = (2.0, 0.04)
"""Levels and share of the value a face's locally balanced colour may lie beyond the real faces' box: its
shading (σ 2–3 %) and the light fit's error where it stands (~2 %) move its median."""
BLOCKS = [SimObject(i + 1, "cube", color, "large", x, 300.0 if i % 2 else 180.0, 0.0, 0.25 * i, default_dims("cube"))
          for i, (color, x) in enumerate(zip(COLORS, (-330.0, -200.0, -70.0, 70.0, 200.0, 330.0), strict=True))]
"""One large block of each colour across the board, each turned differently."""


def top_faces(result) -> list[TopFace]:
    """The top faces of the rendered blocks (ground truth): the pixel of each top's centre."""
    model = CameraModel(K=result.K, distortion=result.distortion, T_world_camera=result.T_world_camera)
    faces = []
    for obj in result.objects:
        (u, v), = model.project([[obj.x, obj.y, obj.dims[2]]])[0]
        assert result.labels[int(round(v)), int(round(u))] == LABEL_OBJECT + obj.id
        faces.append(TopFace(float(u), float(v), obj.color, obj.dims[0], True))
    return faces


@pytest.fixture(scope="module")
def detector():
    return TagDetector(DEFAULT_BOARD.tag_family)


@pytest.fixture(scope="module")
def stations(detector):
    """seed → (look, the calibration of its bare board, the bare board's and the blocks' measurements)."""
    measured = {}
    for seed in SEEDS:
        look = StationLook.sample(seed)
        bare, _ = simulated_frame(camera_seed=seed, seed=seed, look=look)
        blocks, result = simulated_frame(BLOCKS, camera_seed=seed, seed=seed, look=look)
        cal = calibrate(bare, detector=detector)
        bare_look = frame_look("bare", bare, cal, DEFAULT_BOARD, frame_balance(bare, cal, DEFAULT_BOARD))
        blocks_look = frame_look("blocks", blocks, cal, DEFAULT_BOARD, frame_balance(blocks, cal, DEFAULT_BOARD),
                                 top_faces(result))
        measured[seed] = (look, cal, frame_row(bare_look), blocks_look)
    return measured


def value(row: dict, key: str):
    group, name = key.split(".")
    return row[group][name]


def outside(row: dict, tolerances: dict) -> list[str]:
    """The statistics of a measured row beyond the real range widened by their tolerance, described."""
    problems = []
    for key, tolerance in tolerances.items():
        real = LOOKS["ranges"][key]
        low, high, seen = (np.atleast_1d(np.asarray(v, float)) for v in (real["min"], real["max"], value(row, key)))
        if np.any(seen < low - tolerance) or np.any(seen > high + tolerance):
            problems.append(f"{key} {seen.round(4).tolist()} outside {low.round(4).tolist()} … "
                            f"{high.round(4).tolist()} ± {tolerance}")
    return problems


def test_sampled_stations_show_a_real_board_table_and_light(stations):
    """Board cells and their spread, grid lines, mottle, table, light gradient and vignette, colour noise and the
    white balance the detector takes from the board: all within the real stations' ranges."""
    problems = [f"seed {seed}: {p}" for seed, (_, _, bare, _) in stations.items()
                for p in outside(bare, BOARD_TOLERANCES)]
    assert not problems, "\n".join(problems)


def test_sampled_stations_have_a_real_depth_sensor(stations):
    """Depth noise on the bare board after the calibration's correction, its correlation and holes, the tilt and
    offset the calibration fits, and along blocks' edges the registration, ramp and holes: within the real
    ranges; the calibration finds the look's own tilt and bias."""
    problems = []
    for seed, (look, cal, bare, blocks) in stations.items():
        row = frame_row(blocks)
        row["depth"] = {**bare["depth"], **{k: row["depth"][k] for k in
                                            ("registration_share", "edge_ramp_px", "edge_holes_px")}}
        problems += [f"seed {seed}: {p}" for p in outside(row, DEPTH_TOLERANCES)]
        assert cal.depth.offset_mm == pytest.approx(-look.depth_bias_mm, abs=1.5), seed
        assert np.allclose(cal.depth.misalignment_deg, look.depth_tilt_deg, atol=0.3), seed
    assert not problems, "\n".join(problems)


def test_block_faces_take_the_real_colours_shading_and_sides(stations):
    """Every face's locally balanced colour lies in the real faces' box for its colour (with the stated
    tolerance); the faces' spread, texture, highlights and the sides' darkness lie in the real ranges."""
    levels, share = FACE_COLOUR_TOLERANCE
    problems = []
    for seed, (_, _, _, blocks) in stations.items():
        assert sorted(f.color for f in blocks.faces) == sorted(COLORS), f"seed {seed}: a face was not measured"
        problems += [f"seed {seed}: {p}" for p in outside(frame_row(blocks), FACE_TOLERANCES)]
        for face in blocks.faces:
            real = LOOKS["block_colors"][face.color]
            seen = np.asarray(face.local_bgr)
            slack = levels + share * seen
            if np.any(seen < np.asarray(real["min"]) - slack) or np.any(seen > np.asarray(real["max"]) + slack):
                problems.append(f"seed {seed}: {face.color} face {seen.round(1).tolist()} outside {real['min']} … "
                                f"{real['max']}")
    assert not problems, "\n".join(problems)


def test_without_a_look_the_renderer_draws_the_station_its_seed_samples():
    """``look=None`` renders as ``StationLook.sample(seed)`` does (noise, lighting variation, lens distortion and
    a block moving included), and differs from the clean ``StationLook.ideal()``."""
    world_objects = BLOCKS[:3]
    distorted = CameraModel(distortion=np.array([0.12, -0.19, 0.004, 0.007, 0.0]),
                            T_world_camera=invert(lab_extrinsic(2)))
    for model, options in ((lab_camera(1), {"seed": 4}), (distorted, {"noise": False, "depth_bias_mm": 3.0})):
        frames = []
        for look in (None, StationLook.sample(options.get("seed", 0)), StationLook.ideal()):
            world = World(list(world_objects))
            renderer = Renderer(model, look=look, **options)
            first = renderer.render(world, SLEEP, 40.0)
            world.move(1, x=-100.0, y=120.0)
            frames.append((first, renderer.render(world, SLEEP, 40.0)))
        for a, b in zip(frames[0], frames[1], strict=True):
            assert np.array_equal(a.color, b.color) and np.array_equal(a.depth, b.depth)
            assert np.array_equal(a.labels, b.labels)
        assert not np.array_equal(frames[0][0].color, frames[2][0].color)


def test_a_sampled_station_is_reproducible_and_its_blocks_keep_their_colour():
    """The same seed draws the same station, another seed another; a block's colour follows its id wherever it
    stands, so it keeps its colour from frame to frame."""
    assert StationLook.sample(7) == StationLook.sample(7)
    assert StationLook.sample(7) != StationLook.sample(8)
    look = StationLook.sample(7)
    assert np.array_equal(look.block_albedo("red", 3), look.block_albedo("red", 3))
    assert not np.array_equal(look.block_albedo("red", 3), look.block_albedo("red", 4))
    world = World([BLOCKS[0]])
    renderer = Renderer(lab_camera(), look=look, noise=False, lighting=False)
    colours = []
    for x in (-150.0, 150.0):
        world.move(1, x=x, y=250.0)
        frame = renderer.render(world, SLEEP, 40.0)
        renderer.render(world, SLEEP, 40.0)
        colours.append(np.median(frame.color[frame.labels == LABEL_OBJECT + 1], axis=0))
    assert np.allclose(colours[0], colours[1], rtol=0.05, atol=2.0)


def test_station_looks_that_cannot_be_read_are_refused_naming_the_file(tmp_path):
    missing = tmp_path / "none.json"
    with pytest.raises(BadFileError, match=str(missing)):
        StationLook.sample(0, missing)
    corrupt = tmp_path / "corrupt.json"
    corrupt.write_text("{ not json")
    with pytest.raises(BadFileError, match=str(corrupt)):
        StationLook.sample(0, corrupt)
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"format": "armlab-board", "version": 1}))
    with pytest.raises(BadFileError, match=str(other)):
        load_looks(other)
    hollow = tmp_path / "hollow.json"
    hollow.write_text(json.dumps({**LOOKS, "frames": [{"name": "x"}]}))
    with pytest.raises(BadFileError, match=str(hollow)):
        StationLook.sample(0, hollow)


def test_a_look_keeps_the_table_below_the_board():
    with pytest.raises(ValueError, match="below the board"):
        replace(StationLook.ideal(), table_z_mm=2.0)


def test_the_committed_looks_are_what_the_real_frames_measure(detector):
    """Measured again on the real frames, every frame's statistics and every colour's distribution are those
    ``resources/sim/station_looks.json`` holds (the file cannot drift from the corpus)."""
    frames = sorted(p for p in CORPUS.glob("*") if (p / "color.png").exists()) if CORPUS.is_dir() else []
    if not frames:
        print(f"skipped: no real frames at {CORPUS}")
        pytest.skip(f"no real frames at {CORPUS}")
    committed = {row["name"]: row for row in LOOKS["frames"]}
    assert sorted(committed) == sorted(p.name for p in frames if p.name not in LOOKS["skipped"])
    looks = [measure_folder(p, DEFAULT_BOARD, detector) for p in frames if p.name in committed]
    for look in looks:
        assert frame_row(look) == approx_tree(committed[look.name]), look.name
    faces = [face_row(look.name, f) for look in looks for f in look.faces]
    assert color_distributions(faces) == approx_tree(LOOKS["block_colors"])


def approx_tree(document):
    """A JSON tree whose numbers compare within 0.1 % (or 1e-3) and whose nulls stay null."""
    if isinstance(document, dict):
        return {k: approx_tree(v) for k, v in document.items()}
    if isinstance(document, list):
        return [approx_tree(v) for v in document]
    if isinstance(document, float) and math.isfinite(document):
        return pytest.approx(document, rel=1e-3, abs=1e-3)
    return document
