"""Calibration and block detection on real RealSense frames from past lab stations, against their hand labels.

The frames live outside the repository (several sources carry no licence to redistribute), in ``shared/real``
beside it; without them these tests are skipped, saying so.
"""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from armlab.board import DEFAULT_BOARD, TagSpec
from armlab.errors import CalibrationError
from armlab.hardware.frame_folder import load_frame
from armlab.vision.blocks import detect_blocks
from armlab.vision.calibration import calibrate
from armlab.vision.calibration_report import board_flatness
from armlab.vision.label_scoring import Score, score_frame
from armlab.vision.truth import TRUTH_FILE, load_truth

CORPUS = Path(__file__).resolve().parents[2].parent / "shared" / "real"
FRAMES = sorted(p for p in CORPUS.glob("*") if (p / "color.png").exists()) if CORPUS.is_dir() else []
LABELLED = [p for p in FRAMES if (p / TRUTH_FILE).exists()]
STACKS = CORPUS / "f21-course-stacks"
COURSE_POINTS = [
    ((225, 160), (-450, 425, 0)), ((223, 396), (-450, 175, 0)), ((222, 680), (-450, -125, 0)),
    ((648, 160), (0, 425, 0)), ((648, 396), (0, 175, 0)), ((1077, 158), (450, 425, 0)),
    ((1079, 397), (450, 175, 0)), ((1081, 685), (450, -125, 0)),
    ((430, 350), (-200, 225, 117)), ((859, 558), (200, 25, 117)), ((1010, 347), (350, 225, 75)),
    ((290, 549), (-350, 25, 75)),
]
"""The course's pixel → world points for f21-course-stacks (its SOURCE.md): 8 grid points on the board and 4
stack tops, whose z the course states from the blocks' nominal size."""

pytestmark = pytest.mark.skipif(not LABELLED, reason=f"no labelled real frames at {CORPUS}")


@pytest.fixture(scope="module")
def calibrated():
    """Every real colour frame with its default calibration (made once)."""
    return {p.name: (load_frame(p), calibrate(load_frame(p))) for p in FRAMES}


def test_the_default_calibration_works_on_every_real_frame(calibrated):
    """Every frame with three tags seen calibrates; the depth's misalignment is a real camera's (1–3°, a few mm),
    and the corrected bare board reads z = 0: p95 |z| ≤ 2 mm over 25 mm squares."""
    for name, (frame, cal) in calibrated.items():
        about_x, about_y = cal.depth.misalignment_deg
        assert np.hypot(about_x, about_y) < 3.5, name
        assert abs(cal.depth.offset_mm) < 40.0, name
        assert cal.reprojection_error_px < 1.5, name
        flat = board_flatness(frame, cal, DEFAULT_BOARD)
        assert flat.cells > 300 and flat.cell_p95_mm <= 2.0, f"{name}: {flat}"


def test_pixels_land_where_the_course_measured_them(calibrated):
    """f21-course-stacks: board points within 5 mm in x, y and z; stack tops within 5 mm in x and y, and their
    height within 10 mm of the stated 3 × 39 / 3 × 25 mm (the frame's depth reads them 5–8 mm lower)."""
    if STACKS.name not in calibrated:
        pytest.skip(f"{STACKS} is not in the corpus")
    frame, cal = calibrated[STACKS.name]
    depth = frame.depth_mm()
    for pixel, world in COURSE_POINTS:
        seen = cal.world_at_pixel(depth, pixel)
        assert seen is not None
        error = seen - np.array(world, float)
        if world[2] == 0:
            assert np.linalg.norm(error) <= 5.0, (pixel, world, seen)
        else:
            assert np.hypot(error[0], error[1]) <= 5.0 and abs(error[2]) <= 10.0, (pixel, world, seen)


def test_detection_meets_its_targets_on_the_labelled_frames(calibrated):
    """Pooled over every labelled frame: recall, precision and colour ≥ 0.97, size ≥ 0.98, stack level ≥ 0.95
    (blocks under a stack's top included, scored at its pixel as the labels carry them)."""
    pooled = Score()
    for folder in LABELLED:
        frame, cal = calibrated[folder.name]
        pooled.add(score_frame(detect_blocks(frame, cal), cal, load_truth(folder), folder.name))
    figures = pooled.figures()
    report = "; ".join(pooled.misses + pooled.mislabels + pooled.false_positives)
    assert figures["recall"] >= 0.97 and figures["precision"] >= 0.97, report
    assert figures["colour"] >= 0.97 and figures["size"] >= 0.98 and figures["stack_level"] >= 0.95, report


def test_nothing_is_reported_off_the_board_or_on_the_arm(calibrated):
    """Frames without joint angles: no block or distractor on the arm (joined to its base), none beyond the board."""
    for name, (frame, cal) in calibrated.items():
        found = detect_blocks(frame, cal)
        (x0, x1), (y0, y1) = DEFAULT_BOARD.extent_x, DEFAULT_BOARD.extent_y
        for thing in (*found.blocks, *found.distractors):
            assert x0 <= thing.x <= x1 and y0 <= thing.y <= y1, (name, thing)
            assert not (abs(thing.x) < 60.0 and -175.0 < thing.y < 60.0), f"{name}: {thing} on the arm's base"


def test_a_camera_that_cannot_be_working_is_refused_saying_why(calibrated):
    frame, _ = calibrated[LABELLED[0].name]
    with pytest.raises(CalibrationError, match="other units"):
        calibrate(replace(frame, depth_scale=0.01))
    board_only = frame.depth.copy()
    board_only[100:, 150:1150] = 0
    with pytest.raises(CalibrationError, match="data at only"):
        calibrate(replace(frame, depth=board_only))
    moved = tuple(TagSpec(t.id, t.x + (90.0 if t.id in (2, 3) else 0.0), t.y, t.z, t.yaw, t.size_mm)
                  for t in DEFAULT_BOARD.tags)
    with pytest.raises(CalibrationError, match="do not fit the board layout"):
        calibrate(frame, replace(DEFAULT_BOARD, tags=moved))
