"""``armlab detect`` on saved frame folders: the docs/architecture.md document, with and without a calibration file."""

import json
import math

import pytest

from armlab.cli.main import main
from armlab.hardware.frame_folder import save_frame
from armlab.hardware.sim.frames import simulated_frame
from armlab.hardware.sim.scenes import make_scene
from armlab.vision.calibration import calibrate, save_calibration


@pytest.fixture(scope="module")
def frame_dir(tmp_path_factory, tag_detector):
    """A saved frame of Sort 'n stack level 3 (with distractors) and its calibration file."""
    folder = tmp_path_factory.mktemp("frame")
    frame, result = simulated_frame(make_scene("sort_n_stack", 3, seed=2), camera_seed=21)
    save_frame(frame, folder)
    save_calibration(folder / "calibration.json", calibrate(frame, detector=tag_detector))
    return folder, result


def _run(capsys, *argv):
    code = main(["detect", *map(str, argv)])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_detect_prints_blocks_and_distractors_in_world_mm(frame_dir, capsys, tmp_path):
    folder, result = frame_dir
    code, out, err = _run(capsys, folder, "--calibration", folder / "calibration.json", "--image",
                          tmp_path / "drawn.png")
    assert code == 0, err
    doc = json.loads(out)
    assert set(doc) == {"blocks", "distractors"}
    cubes = [o for o in result.objects if o.kind == "cube"]
    assert doc["blocks"] and len(doc["blocks"]) <= len(cubes)
    for block in doc["blocks"]:
        assert set(block) - {"below"} == {"color", "size", "x", "y", "z", "yaw_deg", "stack_level"}
        assert len(block.get("below", [])) == block["stack_level"]
        assert any(abs(block["x"] - o.x) < 3 and abs(block["y"] - o.y) < 3 and block["color"] == o.color
                   and abs((block["yaw_deg"] - math.degrees(o.yaw) + 45.0) % 90.0 - 45.0) < 3.0 for o in cubes)
    assert {d["kind"] for d in doc["distractors"]} <= {"cylinder", "triangle"}
    assert all(set(d) == {"x", "y", "z", "kind"} for d in doc["distractors"])
    assert (tmp_path / "drawn.png").stat().st_size > 0


def test_without_a_calibration_file_the_frame_calibrates_itself(frame_dir, capsys):
    folder, _ = frame_dir
    with_file = json.loads(_run(capsys, folder, "--calibration", folder / "calibration.json")[1])
    code, out, _ = _run(capsys, folder)
    assert code == 0
    assert json.loads(out) == with_file


def test_bad_input_exits_with_a_one_line_message(frame_dir, capsys, tmp_path):
    folder, _ = frame_dir
    code, out, err = _run(capsys, tmp_path / "missing")
    assert code == 1 and not out and err.count("\n") == 1 and "not a frame folder" in err
    (tmp_path / "bad.json").write_text("{}")
    code, _, err = _run(capsys, folder, "--calibration", tmp_path / "bad.json")
    assert code == 1 and "bad.json" in err
    code, _, err = _run(capsys, folder, "--colors", tmp_path / "bad.json")
    assert code == 1 and "colour file" in err
