"""The labelling tool's model: it starts from truth.json or from the detections, edits with undo, refuses invalid
values, saves what it reads back, leaves a bad truth.json alone and draws every piece."""

from __future__ import annotations

import math

import numpy as np
import pytest

from armlab.errors import BadFileError
from armlab.hardware.frame_folder import save_frame
from armlab.hardware.sim.frames import simulated_frame
from armlab.hardware.sim.scenes import make_scene
from armlab.vision.blocks import detect_blocks
from armlab.vision.calibration import calibrate
from armlab.vision.labelling import LabellingModel, label_color
from armlab.vision.truth import COLORS, LABEL_COLOR, TRUTH_FILE, Piece, Truth, load_truth, save_truth

NEAR_PX = 4.0
"""How close (px) a piece started from a detection lies to where the calibration projects the true block."""


@pytest.fixture(scope="module")
def scene(tag_detector):
    """Pick 'n sort level 2 (six single blocks): the frame, its render (ground truth) and calibration."""
    frame, result = simulated_frame(make_scene("pick_n_sort", 2, seed=4), camera_seed=21)
    return frame, result, calibrate(frame, detector=tag_detector)


@pytest.fixture(scope="module")
def stacked_scene(tag_detector):
    """Sort 'n stack level 3, seed 0: stacks two high and distractors."""
    frame, result = simulated_frame(make_scene("sort_n_stack", 3, seed=0), camera_seed=21)
    return frame, result, calibrate(frame, detector=tag_detector)


@pytest.fixture
def folder(scene, tmp_path):
    return save_frame(scene[0], tmp_path / "frame")


@pytest.fixture
def model(scene, folder):
    return LabellingModel(folder, scene[0], scene[2])


def _top_pixel(calibration, thing):
    """Image pixel (u, v) of the centre of a simulated object's top face."""
    return calibration.world_to_pixel([(thing.x, thing.y, thing.z + thing.dims[2])])[0]


def test_a_new_model_starts_with_a_piece_per_detected_block_where_the_block_is(model, scene):
    frame, result, calibration = scene
    assert len(model.pieces) == len(result.objects)
    assert model.truth.calibration_ok and not model.dirty and "detections" in model.start_message
    for thing in result.objects:
        u, v = _top_pixel(calibration, thing)
        near = [p for p in model.pieces if math.hypot(p.u - u, p.v - v) < NEAR_PX]
        assert len(near) == 1, f"one piece within {NEAR_PX} px of the {thing.color} block at ({u:.0f}, {v:.0f})"
        piece = near[0]
        assert (piece.kind, piece.color, piece.size, piece.stack_level) == \
            ("cube", LABEL_COLOR.get(thing.color, thing.color), thing.size, 0)
    assert not (model.folder / TRUTH_FILE).exists(), "nothing is written before saving"


def test_without_a_calibration_the_model_calibrates_from_the_frame(scene, folder):
    model = LabellingModel.open(folder)
    assert model.calibration is not None and model.calibration_error is None
    assert len(model.pieces) == len(scene[1].objects)


def test_a_frame_that_does_not_calibrate_starts_empty_with_the_reason(tmp_path):
    frame, _ = simulated_frame(make_scene("pick_n_sort", 1, seed=0), camera_seed=21, tags=())
    model = LabellingModel(save_frame(frame, tmp_path / "frame"), frame)
    assert model.pieces == () and not model.truth.calibration_ok
    assert model.calibration is None and model.calibration_error
    assert model.calibration_error in model.start_message


def test_hidden_blocks_share_their_tops_pixel_and_distractors_have_no_size(stacked_scene, tmp_path):
    frame, _, calibration = stacked_scene
    model = LabellingModel(save_frame(frame, tmp_path / "frame"), frame, calibration)
    detections = detect_blocks(frame, calibration)
    stacks = [top for top in detections.blocks if top.below]
    assert stacks, "the scene's stacks are detected"
    for top in stacks:
        u, v = calibration.world_to_pixel([(top.x, top.y, top.z)])[0]
        at_top = [p for p in model.pieces if math.hypot(p.u - u, p.v - v) < 0.1]
        assert [(p.kind, p.color, p.stack_level) for p in at_top] == \
            [("cube", label_color(b.color), b.stack_level) for b in (*top.below, top)]
    hidden = model.pieces.index(at_top[0])
    assert model.piece_at(u, v) == hidden, "of a stack's pieces a click picks the first"
    model.select(hidden + 1)
    assert model.piece_at(u, v) == hidden + 1, "… or the selected one"
    distractors = [p for p in model.pieces if p.kind == "distractor"]
    assert len(distractors) == len(detections.distractors)
    assert all(p.size is None and p.color in COLORS for p in distractors)


def test_station_colours_become_label_colours():
    assert [label_color(c) for c in ("purple", "red", "unknown", "other")] == ["violet", "red", "other", "other"]


def test_add_move_set_delete_and_undo(model):
    start = model.truth
    n = len(model.pieces)
    model.add(100.0, 600.0, color="blue", size="small", stack_level=1)
    assert model.pieces[n] == Piece(100.0, 600.0, "cube", "blue", "small", 1) and model.selected == n
    assert model.dirty and model.piece_at(105, 603) == n and model.piece_at(130, 600) is None
    model.move(n, 140.0, 620.0)
    model.move(n, 150.0, 630.0, merge=True)
    assert (model.pieces[n].u, model.pieces[n].v) == (150.0, 630.0)
    model.set(n, color="violet", note="under the gripper", touching=True)
    assert (model.pieces[n].color, model.pieces[n].note, model.pieces[n].touching) == ("violet", "under the gripper",
                                                                                        True)
    model.set(n, kind="distractor")
    assert model.pieces[n].size is None, "a distractor has no size"
    model.delete(0)
    assert len(model.pieces) == n and model.selected == n - 1, "the selection follows its piece"
    model.undo()
    assert len(model.pieces) == n + 1 and model.selected == n
    model.undo()
    assert (model.pieces[n].kind, model.pieces[n].size) == ("cube", "small")
    model.undo()
    assert model.pieces[n].color == "blue"
    model.undo()
    assert (model.pieces[n].u, model.pieces[n].v) == (100.0, 600.0), "a merged drag is one undo step"
    model.undo()
    assert model.truth == start and not model.dirty
    model.undo()
    assert model.truth == start, "undo with nothing left to undo does nothing"


@pytest.mark.parametrize(("fields", "named"), [
    ({"kind": "ball"}, "kind"), ({"color": "purple"}, "color"), ({"size": "huge"}, "size"),
    ({"stack_level": -1}, "stack_level"), ({"stack_level": 1.5}, "stack_level"), ({"on_board": "yes"}, "on_board"),
    ({"note": 3}, "note"), ({"yaw": 10}, "yaw"),
])
def test_invalid_values_raise_value_error_naming_the_field_and_change_nothing(model, fields, named):
    before = model.truth
    with pytest.raises(ValueError, match=named):
        model.set(0, **fields)
    assert model.truth == before and not model.can_undo


def test_add_refuses_invalid_values_too(model):
    with pytest.raises(ValueError, match="color"):
        model.add(10, 10, color="pink")
    with pytest.raises(ValueError, match="finite"):
        model.add(float("nan"), 10)
    assert not model.can_undo


def test_save_writes_what_load_truth_reads_back(model):
    model.add(321.37, 456.78, kind="unsure", color="other", size=None)
    model.move(0, 12.345, 67.891)
    path = model.save()
    assert path == model.folder / TRUTH_FILE and not model.dirty
    assert load_truth(model.folder) == model.truth
    reopened = LabellingModel(model.folder, model.frame, model.calibration)
    assert reopened.truth == model.truth and "Loaded" in reopened.start_message


def test_saving_keeps_the_other_contents_of_truth_json(scene, folder):
    kept = Truth((Piece(10.0, 20.0),), calibration_ok=False, excluded=("the arm",), labeller_notes="by hand",
                 extra={"camera": "lab 2"})
    save_truth(folder, kept)
    model = LabellingModel(folder, scene[0], scene[2])
    assert model.truth == kept
    model.set(0, color="green")
    model.save()
    saved = load_truth(folder)
    assert (saved.excluded, saved.labeller_notes, saved.extra, saved.calibration_ok) == \
        (("the arm",), "by hand", {"camera": "lab 2"}, False)
    assert saved.pieces[0].color == "green"


@pytest.mark.parametrize("content", [b"[]", b"{not json", b'{"pieces": [{"u": 1, "v": 2, "kind": "ball"}]}'])
def test_a_bad_truth_json_is_reported_and_left_untouched(scene, folder, content):
    path = folder / TRUTH_FILE
    path.write_bytes(content)
    with pytest.raises(BadFileError, match=TRUTH_FILE):
        LabellingModel(folder, scene[0], scene[2])
    assert path.read_bytes() == content


def test_the_overlay_draws_every_piece_on_a_copy_of_the_frame(model, scene):
    frame = scene[0]
    model.add(100.0, 600.0, kind="distractor")
    plain = model.overlay()
    assert plain.shape == frame.color.shape and plain.dtype == np.uint8
    for piece in model.pieces:
        u, v = round(piece.u), round(piece.v)
        window = (slice(v - 6, v + 7), slice(u - 6, u + 7))
        assert np.any(plain[window] != frame.color[window]), f"nothing drawn at ({u}, {v})"
    model.select(0)
    u, v = round(model.pieces[0].u), round(model.pieces[0].v)
    window = (slice(v - 20, v + 21), slice(u - 20, u + 21))
    assert np.any(model.overlay()[window] != plain[window]), "the selected piece is highlighted"
    assert model.caption(0).startswith("0 ") and model.caption(len(model.pieces) - 1).endswith("distr")
