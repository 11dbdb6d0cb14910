"""Simulated frames with ground truth: the labels computed from the world, `armlab sim-frame` writing frame
folders (and refusing, with nothing left behind), and `armlab score` scoring them as it scores real ones."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from armlab.board import DEFAULT_BOARD
from armlab.cli.main import main
from armlab.cli.score import score_folder
from armlab.cli.sim_frame import write_sim_frames
from armlab.hardware.frame_folder import load_frame
from armlab.hardware.sim import props
from armlab.hardware.sim import truth_labels as truth_labels_module
from armlab.hardware.sim.frames import simulated_frame
from armlab.hardware.sim.objects import SimObject, default_dims
from armlab.hardware.sim.render import LABEL_OBJECT, CameraModel, lab_camera
from armlab.hardware.sim.truth_labels import frame_truth
from armlab.vision.label_scoring import FIGURES
from armlab.vision.truth import load_truth

FRAME_FILES = {"color.png", "depth.png", "camera.json", "joints.json", "truth.json", "SOURCE.md"}


def block(oid, x, y, z=0.0, yaw=0.0, size="large", color="red", kind="cube"):
    return SimObject(oid, kind, color, size, x, y, z, yaw, default_dims(kind, size))


def scene():
    tag = DEFAULT_BOARD.tags[2]
    return [
        block(1, -150, 200, yaw=0.2), block(2, -144, 203, z=38.0, yaw=0.25, color="blue"),
        block(3, -146, 204, z=76.0, yaw=0.6, size="small", color="yellow"),
        block(4, 150, 200, color="cyan"),
        block(5, 0, 330, color="green", kind="bar"),
        block(6, 200, 100, color="orange"), block(7, 238.3, 100, color="green"),
        block(8, tag.x, tag.y + tag.printed_mm / 2 + 19.3, color="purple"),
        block(9, 420, 150, color="red"),
        props.hand(10, (370.0, 150.0), math.pi, 100.0),
        props.cable(11, [(-620, 60, -12), (-565, 60, -12), (-550, 60, 0), (-420, 90, 0)], "black"),
    ]


@pytest.fixture(scope="module", params=[np.zeros(5), np.array([0.12, -0.3, 0.0, 0.0, 0.2])], ids=["ideal", "distorted"])
def labelled(request):
    model = CameraModel(distortion=request.param, T_world_camera=lab_camera(3).T_world_camera)
    _, result = simulated_frame(scene(), camera=model)
    return result, model, frame_truth(result)


def pieces_at(truth, uv, radius=3.0):
    return [p for p in truth.pieces if math.hypot(p.u - uv[0], p.v - uv[1]) <= radius]


def test_a_stack_is_labelled_at_its_top_face_centre_level_by_level(labelled):
    result, model, truth = labelled
    uv = model.project([(-146.0, 204.0, 101.0)])[0][0]
    stack = sorted(pieces_at(truth, uv, 0.2), key=lambda p: p.stack_level)
    assert [(p.color, p.size, p.stack_level, p.kind) for p in stack] == [
        ("red", "large", 0, "cube"), ("blue", "large", 1, "cube"), ("yellow", "small", 2, "cube")]
    assert result.labels[round(uv[1]), round(uv[0])] == LABEL_OBJECT + 3
    assert "under" in stack[0].note and "under" not in stack[2].note


def test_each_visible_piece_is_labelled_where_the_frame_shows_it(labelled):
    result, _, truth = labelled
    for piece in truth.pieces:
        if piece.stack_level == 0 and piece.kind != "unsure":
            label = int(result.labels[round(piece.v), round(piece.u)])
            assert label >= LABEL_OBJECT, piece


def test_kinds_colours_sizes_and_touching_follow_the_pieces(labelled):
    _, model, truth = labelled
    by_object = {int(p.note.split("(object ")[1].split(")")[0]): p for p in truth.pieces}
    assert (by_object[4].kind, by_object[4].color, by_object[4].size) == ("distractor", "other", None)
    assert (by_object[5].kind, by_object[5].color, by_object[5].size) == ("distractor", "green", None)
    assert (by_object[8].kind, by_object[8].color) == ("cube", "violet")
    assert by_object[6].touching and by_object[7].touching
    assert not any(by_object[i].touching for i in (1, 2, 3, 4, 5, 8))
    assert "against tag 3" in by_object[8].note
    assert by_object[11].kind == "distractor" and by_object[11].on_board and "runs off the board" in by_object[11].note
    assert 9 not in by_object or by_object[9].kind == "unsure", "the cube under the hand is not scored"
    assert 10 not in by_object and any("hand" in e and "right edge" in e for e in truth.excluded)
    assert truth.calibration_ok and all(p.on_board for p in truth.pieces)


def test_sim_frame_writes_frame_folders_that_score_like_real_ones(tmp_path, capsys):
    out = tmp_path / "frames"
    assert main(["sim-frame", str(out), "--scene", "lab_mixed:2", "--seed", "3", "--count", "2",
                 "--camera-seed", "7"]) == 0
    doc = json.loads(capsys.readouterr().out)
    folders = [out / f"lab_mixed_level2_seed{s}" for s in (3, 4)]
    assert [f["folder"] for f in doc["frames"]] == [str(f) for f in folders]
    assert sorted(tmp_path.iterdir()) == [out] and sorted(out.iterdir()) == folders
    for folder in folders:
        assert {p.name for p in folder.iterdir()} == FRAME_FILES
        assert load_frame(folder).joints is not None
        source = (folder / "SOURCE.md").read_text()
        assert "simulated" in source and "`lab_mixed` level 2" in source and "pose seed 7" in source
        truth = load_truth(folder)
        scored = sum(p.scored_cube for p in truth.pieces)
        distractors = sum(p.kind == "distractor" and p.on_board for p in truth.pieces)
        document = score_folder(folder).score.to_dict()
        assert document["counts"]["labelled_cubes"] == scored > 0
        assert document["counts"]["labelled_distractors"] == distractors > 0
        assert 0 < document["counts"]["matched"] <= scored
        assert set(document["figures"]) == set(FIGURES) and all(0.0 <= v <= 1.0 for v in document["figures"].values())


def test_score_finds_every_cube_of_a_plain_event_scene(tmp_path):
    for frame in write_sim_frames(tmp_path / "plain", "pick_n_sort", 1, seed=0, count=3):
        document = score_folder(frame["folder"]).score.to_dict()
        assert document["counts"]["labelled_cubes"] == 3
        assert document["figures"]["recall"] == 1.0, document["misses"]


def test_the_same_seeds_write_the_same_truth(tmp_path):
    first, second = (write_sim_frames(tmp_path / name, "lab_stacks", 2, seed=5) for name in ("a", "b"))
    texts = [(tmp_path / name / "lab_stacks_level2_seed5" / "truth.json").read_text() for name in ("a", "b")]
    assert texts[0] == texts[1] and first[0]["pieces"] == second[0]["pieces"]


@pytest.mark.parametrize(("args", "says"), [
    (["--scene", "lab_nowhere:1"], "lab_nowhere"),
    (["--scene", "lab_blocks:7"], "levels"),
    (["--scene", "lab_blocks:x"], "level after ':'"),
    (["--count", "0"], "at least one"),
])
def test_bad_arguments_are_one_line_errors_and_write_nothing(tmp_path, capsys, args, says):
    assert main(["sim-frame", str(tmp_path / "out"), *args]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("armlab:") and "\n" not in err and says in err
    assert list(tmp_path.iterdir()) == []


def test_an_occupied_or_unwritable_folder_is_refused_and_left_as_it_was(tmp_path, capsys):
    occupied = tmp_path / "occupied"
    occupied.mkdir()
    (occupied / "keep.txt").write_text("mine")
    (tmp_path / "a_file").write_text("")
    for target, says in ((occupied, "not empty"), (tmp_path / "a_file" / "out", "cannot write")):
        assert main(["sim-frame", str(target), "--scene", "pick_n_sort:1"]) == 1
        err = capsys.readouterr().err.strip()
        assert err.startswith("armlab:") and "\n" not in err and says in err and str(target.parent.name) in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file", "occupied"]
    assert [p.name for p in occupied.iterdir()] == ["keep.txt"]


def test_a_failure_half_way_leaves_nothing_behind(tmp_path, monkeypatch):
    calls = []

    def failing(result):
        calls.append(result)
        if len(calls) == 2:
            raise RuntimeError("disk on fire")
        return frame_truth(result)

    monkeypatch.setattr(truth_labels_module, "frame_truth", failing)
    (tmp_path / "out").mkdir()
    with pytest.raises(RuntimeError, match="disk on fire"):
        write_sim_frames(tmp_path / "out", "pick_n_sort", 1, count=3)
    assert [p.name for p in tmp_path.iterdir()] == ["out"] and list((tmp_path / "out").iterdir()) == []


def test_building_the_command_line_does_not_load_the_simulator():
    code = ("import sys; from armlab.cli.main import build_parser; build_parser(); "
            "print([m for m in ('armlab.hardware.sim.render', 'armlab.hardware.sim.truth_labels', "
            "'armlab.hardware.sim.lab_scenes', 'armlab.hardware.frame_folder') if m in sys.modules])")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert loaded.strip() == "[]"
