"""Bad input on the real command line: degenerate camera matrices, malformed calibration records, output paths the
commands cannot write and argument mistakes each end in exactly one ``armlab: …`` line on stderr, a non-zero exit,
nothing on stdout and nothing written; what the commands print is strict JSON."""

import json
import os
import shutil

import pytest
from cli_helpers import run

from armlab.board import BOARDS_DIR
from armlab.cli.arguments import USAGE_ERROR
from armlab.errors import ArmLabError
from armlab.hardware.frame_folder import load_frame
from armlab.json_output import finite_or_none, json_text
from armlab.vision.calibration import calibrate, save_calibration


@pytest.fixture(scope="module")
def record(frame_dir, tmp_path_factory):
    """A valid calibration record of ``frame_dir`` as a JSON document."""
    path = tmp_path_factory.mktemp("record") / "calibration.json"
    save_calibration(path, calibrate(load_frame(frame_dir)))
    return json.loads(path.read_text())


def fails(capsys, *argv, status: int = 1) -> str:
    """The one stderr line of ``armlab ARGV``, which must fail with ``status`` and print nothing on stdout."""
    code, out, err = run(capsys, *argv)
    assert (code, out) == (status, ""), err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("armlab: ") and "Traceback" not in err, err
    return lines[0]


def files_in(folder) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def strict_json(text: str):
    """``text`` parsed as JSON that holds no NaN or infinity."""
    def refuse(constant):
        raise AssertionError(f"{constant} in the JSON output")

    return json.loads(text, parse_constant=refuse)


def frame_with_camera(frame_dir, tmp_path, **changes):
    """A copy of ``frame_dir`` whose camera.json has ``changes``."""
    folder = tmp_path / "bad_frame"
    shutil.copytree(frame_dir, folder)
    camera = json.loads((folder / "camera.json").read_text())
    camera.update(changes)
    (folder / "camera.json").write_text(json.dumps(camera))
    return folder


DEGENERATE_CAMERAS = {
    "K all zeros": ({"K": [[0.0] * 3] * 3}, "K must be"),
    "fx 0": ({"K": [[0.0, 0.0, 640.0], [0.0, 900.0, 360.0], [0.0, 0.0, 1.0]]}, "fx is 0"),
    "K[2][2] 0": ({"K": [[900.0, 0.0, 640.0], [0.0, 900.0, 360.0], [0.0, 0.0, 0.0]]}, "[0, 0, 1]"),
    "fx 1e300": ({"K": [[1e300, 0.0, 640.0], [0.0, 1e300, 360.0], [0.0, 0.0, 1.0]]}, "fx is 1e+300"),
    "principal point outside": ({"K": [[900.0, 0.0, 5000.0], [0.0, 900.0, 360.0], [0.0, 0.0, 1.0]]}, "outside"),
    "distortion 1e6": ({"distortion": [1e6, 0.0, 0.0, 0.0, 0.0]}, "distortion"),
}


@pytest.mark.parametrize("command", ["calibrate", "detect"])
@pytest.mark.parametrize("case", list(DEGENERATE_CAMERAS))
def test_a_degenerate_camera_matrix_is_named_before_opencv_sees_it(frame_dir, tmp_path, capsys, command, case):
    changes, says = DEGENERATE_CAMERAS[case]
    folder = frame_with_camera(frame_dir, tmp_path, **changes)
    output = "--save" if command == "calibrate" else "--image"
    target = tmp_path / ("out.json" if command == "calibrate" else "out.png")
    line = fails(capsys, command, folder, output, target)
    assert "camera.json" in line and says in line
    assert not target.exists()


def edited(record, **changes) -> dict:
    document = json.loads(json.dumps(record))
    for dotted, value in changes.items():
        *parents, key = dotted.split("__")
        place = document
        for parent in parents:
            place = place[parent]
        place[key] = value
    return document


NAN = float("nan")
BAD_RECORDS = {
    "not an object": ("[]", "object"),
    "deeply nested": ("[" * 100_000 + "]" * 100_000, "nested too deeply"),
    "K with NaN": ({"K": [[NAN, 0.0, 640.0], [0.0, 900.0, 360.0], [0.0, 0.0, 1.0]]}, "K[0][0] must be a finite number"),
    "K all zeros": ({"K": [[0.0] * 3] * 3}, "K must be"),
    "fx 0": ({"K": [[0.0, 0.0, 640.0], [0.0, 900.0, 360.0], [0.0, 0.0, 1.0]]}, "fx is 0"),
    "K rows of text": ({"K": ["abc", "def", "ghi"]}, "K[0] must be a list"),
    "depth offset NaN": ({"depth_correction__offset_mm": NAN},
                         "the depth correction's offset_mm must be a finite number"),
    "depth correction a list": ({"depth_correction": []}, "the depth correction must be"),
    "depth scale 0": ({"depth_correction__scale": 0.0}, "scale"),
    "homography NaN": ({"homography": [[NAN] * 3] * 3}, "homography[0][0] must be a finite number"),
    "homography singular": ({"homography": [[1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]}, "singular"),
    "extrinsic a reflection": ({"extrinsic": [[1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, -1.0, 900.0], [0, 0, 0, 1.0]]},
                               "not a rotation"),
    "width text": ({"width": "1280"}, "width must be a whole number"),
}


@pytest.mark.parametrize("case", list(BAD_RECORDS))
def test_a_malformed_calibration_record_is_refused_and_left_untouched(frame_dir, record, tmp_path, capsys, case):
    content, says = BAD_RECORDS[case]
    text = content if isinstance(content, str) else json.dumps(edited(record, **content))
    path = tmp_path / "calibration.json"
    path.write_text(text)
    line = fails(capsys, "detect", frame_dir, "--calibration", path, "--image", tmp_path / "drawn.png")
    assert str(path) in line and "not a valid calibration" in line and says in line
    assert path.read_text() == text and files_in(tmp_path) == ["calibration.json"]


def test_a_frame_without_a_visible_grid_prints_null_not_nan(frame_dir, tmp_path, capsys):
    layout = json.loads((BOARDS_DIR / "rob550.json").read_text())
    layout.update(grid_x=[1800.0, 1900.0], grid_y=[1800.0, 1900.0])  # far outside the camera's view
    (tmp_path / "board.json").write_text(json.dumps(layout))
    status, out, err = run(capsys, "calibrate", frame_dir, "--board", tmp_path / "board.json",
                           "--save", tmp_path / "cal.json", "--report", tmp_path / "report")
    assert status == 0, err
    printed = strict_json(out)
    assert printed["grid_corners"] == 0 and printed["grid_rms_px"] is None
    assert strict_json((tmp_path / "cal.json").read_text())["grid_rms_px"] is None
    assert strict_json((tmp_path / "report" / "report.json").read_text())["grid_validation"]["rms_px"] is None
    status, out, err = run(capsys, "detect", frame_dir, "--calibration", tmp_path / "cal.json")
    assert status == 0 and strict_json(out) == {"blocks": [], "distractors": []}, err


def output_cases(tmp_path):
    """(option, path, what the message says) for places no command can write."""
    (tmp_path / "a_file").write_text("")
    (tmp_path / "a_folder").mkdir()
    return [
        (tmp_path / "a_folder", "it is a folder"),
        (tmp_path / "missing" / "out{ext}", "does not exist"),
        (tmp_path / "a_file" / "out{ext}", "is a file, not a folder"),
        (tmp_path / "out.txt", "unknown extension '.txt'"),
    ]


@pytest.mark.parametrize(("command", "option", "ext"), [
    ("calibrate", "--save", ".json"),
    ("detect", "--image", ".png"),
    ("learn-colors", "--save", ".json"),
])
def test_an_output_file_that_cannot_be_written_is_refused_before_any_work(frame_dir, tmp_path, capsys, command,
                                                                           option, ext):
    for target, says in output_cases(tmp_path):
        before = files_in(tmp_path)
        path = str(target).format(ext=ext)
        line = fails(capsys, command, frame_dir, option, path)
        assert line.startswith(f"armlab: cannot write {option} {path}: ") and says in line
        assert files_in(tmp_path) == before


def test_an_output_folder_that_cannot_be_written_is_refused(frame_dir, tmp_path, capsys):
    (tmp_path / "a_file").write_text("")
    for command in (["calibrate", frame_dir, "--report"], ["sim-frame"]):
        for target, says in ((tmp_path / "a_file", "it is a file"), (tmp_path / "missing" / "out", "does not exist")):
            line = fails(capsys, *command, target)
            assert "cannot write" in line and str(target) in line and says in line
    assert files_in(tmp_path) == ["a_file"]


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write into any folder")
def test_a_folder_without_write_permission_is_refused(frame_dir, tmp_path, capsys):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        for argv in (["calibrate", frame_dir, "--save", locked / "cal.json"], ["label", locked]):
            assert "not writable" in fails(capsys, *argv)
        assert not list(locked.iterdir())
    finally:
        locked.chmod(0o700)


def test_other_writing_commands_check_their_folders_and_arguments(tmp_path, capsys):
    (tmp_path / "a_file").write_text("")
    line = fails(capsys, "install-launcher", "--applications-dir", tmp_path / "a_file", "--desktop-dir", tmp_path)
    assert line == f"armlab: cannot write --applications-dir {tmp_path / 'a_file'}: it is a file; give a folder"
    assert "each at least 2" in fails(capsys, "calibrate-intrinsics", tmp_path / "a.png", "--pattern", "1x1")
    assert files_in(tmp_path) == ["a_file"]


def test_a_non_finite_number_is_named_and_never_printed():
    with pytest.raises(ArmLabError, match=r"the result's blocks\[1\]\.z is not a finite number"):
        json_text({"blocks": [{"z": 1.0}, {"z": float("nan")}]})
    assert json_text({"grid_rms_px": finite_or_none(float("nan"))}) == '{\n  "grid_rms_px": null\n}\n'


def test_an_event_level_the_event_lacks_is_one_line(capsys):
    assert "to_the_sky has level 1, not 2" in fails(capsys, "event", "to_the_sky", "--level", "2", "--headless")
    assert "levels 1, 2, 3, not 9" in fails(capsys, "event", "pick_n_sort", "--level", "9")


@pytest.mark.parametrize("speed", ["0", "-1", "nan", "inf", "fast"])
def test_event_speed_must_be_a_finite_positive_factor(capsys, speed):
    line = fails(capsys, "event", "pick_n_sort", "--speed", speed, status=USAGE_ERROR)
    assert line.startswith("armlab: event: argument --speed: ") and line.endswith("see armlab event --help")


@pytest.mark.parametrize(("argv", "says"), [
    (["detect"], "armlab: detect: the following arguments are required: frame_dir; see armlab detect --help"),
    (["calibrate", "f", "--method", "x"], "armlab: calibrate: argument --method: invalid choice"),
    (["sim-frame", "out", "--count", "two"], "armlab: sim-frame: argument --count: invalid int value"),
    (["fk", "1", "2"], "armlab: fk: the following arguments are required"),
    (["score", "f", "--bogus"], "armlab: unrecognized arguments: --bogus"),
    (["no-such-command"], "armlab: argument"),
    (["--seed", "x"], "armlab: argument --seed: invalid int value"),
    (["calibrate-intrinsics", "a.png", "--square", "0"], "armlab: calibrate-intrinsics: argument --square: '0' must"),
])
def test_argument_mistakes_are_one_line_with_where_to_find_help(capsys, argv, says):
    line = fails(capsys, *argv, status=USAGE_ERROR)
    assert line.startswith(says) and line.endswith("--help")
