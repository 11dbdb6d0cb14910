"""`armlab score` and `armlab learn-colors` on a labelled frame folder: the figures as JSON, what went wrong listed,
and clear one-line errors."""

import json
from dataclasses import replace

import pytest

from armlab.cli.main import main
from armlab.hardware.frame_folder import save_frame
from armlab.hardware.sim.frames import simulated_frame
from armlab.hardware.sim.scenes import make_scene
from armlab.vision.colors import load_colors
from armlab.vision.labelling import LabellingModel
from armlab.vision.truth import load_truth, save_truth


@pytest.fixture(scope="module")
def labelled(tmp_path_factory):
    """Two copies of a simulated frame folder labelled with its own detections; in the second one cube's colour
    is changed."""
    frame, _ = simulated_frame(make_scene("pick_n_sort", 2, seed=4), camera_seed=21)
    right, wrong = tmp_path_factory.mktemp("right"), tmp_path_factory.mktemp("wrong")
    for folder in (right, wrong):
        save_frame(frame, folder)
    LabellingModel.open(right).save()
    truth = load_truth(right)
    first = truth.pieces[0]
    other = "blue" if first.color != "blue" else "red"
    save_truth(wrong, replace(truth, pieces=(replace(first, color=other), *truth.pieces[1:])))
    return right, wrong


def test_score_prints_the_figures_and_the_mislabel(labelled, capsys):
    assert main(["score", str(labelled[1])]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["figures"]["recall"] == 1.0 and doc["figures"]["precision"] == 1.0
    assert doc["figures"]["colour"] < 1.0 and len(doc["mislabels"]) == 1
    assert doc["counts"]["labelled_cubes"] == doc["counts"]["matched"] > 0
    assert "tilted" in doc["calibration"]["depth"]


def test_score_without_labels_or_folder_is_a_one_line_error(tmp_path, capsys):
    frame, _ = simulated_frame()
    save_frame(frame, tmp_path / "unlabelled")
    for folder in (tmp_path / "unlabelled", tmp_path / "missing"):
        assert main(["score", str(folder)]) == 1
        err = capsys.readouterr().err.strip()
        assert err.startswith("armlab:") and "\n" not in err


def test_learn_colors_writes_a_table_and_names_a_colour_its_labels_contradict(labelled, tmp_path, capsys):
    right, wrong = labelled
    assert main(["learn-colors", str(right), "--save", str(tmp_path / "colors.json")]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert sum(doc["pixels"].values()) > 100
    assert load_colors(tmp_path / "colors.json").balance == "board"
    assert main(["learn-colors", str(wrong)]) == 1
    err = capsys.readouterr().err
    assert "faces labelled" in err and "check those labels" in err
