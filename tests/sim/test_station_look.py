"""The simulated camera under measured station looks: sampled stations, measured by the same statistics as the
real frames (``look_comparison``), read like the real stations' frames the looks were measured on
(``resources/sim/station_looks.json``); without a look the renderer draws the station its seed samples.
"""

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from armlab.board import DEFAULT_BOARD
from armlab.cli.sim_frame import write_sim_frames
from armlab.errors import BadFileError
from armlab.hardware.sim.look_comparison import (
    SHOWCASE,
    TOLERANCES,
    disagreements,
    face_colour_disagreements,
    measure_station,
)
from armlab.hardware.sim.objects import COLORS
from armlab.hardware.sim.render import LABEL_OBJECT, CameraModel, Renderer, lab_camera, lab_extrinsic
from armlab.hardware.sim.station_look import StationLook, load_looks
from armlab.hardware.sim.world import World
from armlab.kinematics.geometry import SLEEP
from armlab.kinematics.transforms import invert
from armlab.station.station import build_simulated_station
from armlab.vision.apriltags import TagDetector
from armlab.vision.look_measurement import color_distributions, face_row, frame_row, measure_folder

CORPUS = Path(__file__).resolve().parents[2].parent / "shared" / "real"
SEEDS = (0, 1, 2, 3)
LOOKS = load_looks()
BOARD_KEYS = [k for k in TOLERANCES if k.split(".")[0] in ("board", "table", "lighting")]
DEPTH_KEYS = [k for k in TOLERANCES if k.startswith("depth.")]
FACE_KEYS = [k for k in TOLERANCES if k.startswith("faces.")]
BLOCKS = list(SHOWCASE)


@pytest.fixture(scope="module")
def detector():
    return TagDetector(DEFAULT_BOARD.tag_family)


@pytest.fixture(scope="module")
def stations(detector):
    """seed → the sampled station's measurement (``look_comparison.measure_station``)."""
    return {seed: measure_station(seed, detector) for seed in SEEDS}


def test_sampled_stations_show_a_real_board_table_and_light(stations):
    """Board cells and their spread, grid lines, mottle, table, light gradient and vignette, colour noise and the
    white balance the detector takes from the board: all within the real stations' ranges."""
    problems = [f"seed {seed}: {p}" for seed, m in stations.items()
                for p in disagreements(m.row, LOOKS["ranges"], BOARD_KEYS)]
    assert not problems, "\n".join(problems)


def test_sampled_stations_have_a_real_depth_sensor(stations):
    """Depth noise on the bare board after the calibration's correction, its correlation and holes, the tilt and
    offset the calibration fits, and along blocks' edges the registration, ramp and holes: within the real
    ranges; the calibration finds the look's own tilt and bias."""
    problems = []
    for seed, m in stations.items():
        problems += [f"seed {seed}: {p}" for p in disagreements(m.row, LOOKS["ranges"], DEPTH_KEYS)]
        assert m.calibration.depth.offset_mm == pytest.approx(-m.look.depth_bias_mm, abs=1.5), seed
        assert np.allclose(m.calibration.depth.misalignment_deg, m.look.depth_tilt_deg, atol=0.3), seed
    assert not problems, "\n".join(problems)


def test_block_faces_take_the_real_colours_shading_and_sides(stations):
    """Every face's locally balanced colour lies in the real faces' box for its colour (with the stated
    tolerance); the faces' spread, texture, highlights and the sides' darkness lie in the real ranges."""
    problems = []
    for seed, m in stations.items():
        assert sorted(f.color for f in m.blocks.faces) == sorted(COLORS), f"seed {seed}: a face was not measured"
        problems += [f"seed {seed}: {p}" for p in disagreements(m.row, LOOKS["ranges"], FACE_KEYS)]
        problems += [f"seed {seed}: {p}" for p in face_colour_disagreements(m.blocks, LOOKS["block_colors"])]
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


def test_a_simulated_station_shows_its_seeds_station_unless_asked_for_the_clean_camera(tmp_path):
    """The station's camera draws ``StationLook.sample(seed)``; ``ideal_camera`` (``--ideal-camera``) the clean
    look, and ``armlab sim-frame --ideal-camera`` says so in the frames' SOURCE.md."""
    for ideal, expected in ((False, StationLook.sample(4)), (True, StationLook.ideal())):
        station = build_simulated_station(tmp_path / str(ideal), seed=4, ideal_camera=ideal)
        try:
            assert station.camera.renderer.look == expected
        finally:
            station.close()
    write_sim_frames(tmp_path / "clean", "lab_blocks", 1, seed=2, ideal_camera=True)
    write_sim_frames(tmp_path / "station", "lab_blocks", 1, seed=2)
    clean, station = (tmp_path / name / "lab_blocks_level1_seed2" for name in ("clean", "station"))
    assert "clean rendering" in (clean / "SOURCE.md").read_text()
    assert "StationLook.sample(2)" in (station / "SOURCE.md").read_text()
    assert (clean / "color.png").read_bytes() != (station / "color.png").read_bytes()
