"""``armlab tune``: the colour tuner's window on a saved frame folder; its help and mistakes are those of every
command, one ``armlab: …`` line, and building the command line does not load Qt."""

import subprocess
import sys

import pytest
from cli_helpers import run

from armlab.cli.arguments import USAGE_ERROR
from armlab.cli.main import main
from armlab.vision.colors import colors_to_dict, default_colors, load_colors


def test_tune_help_names_its_frame_folder_and_files(capsys):
    status, out, err = run(capsys, "tune", "--help")
    assert (status, err) == (0, "")
    assert out.startswith("usage: armlab tune [-h] [--calibration FILE] [--colors FILE] frame_dir")
    assert "resources/colors.json" in out


def test_building_the_command_line_and_its_help_do_not_load_qt():
    code = ("import sys; from armlab.cli.main import main\n"
            "try:\n    main(['tune', '--help'])\nexcept SystemExit:\n    pass\n"
            "print('LOADED', [m for m in sys.modules if m.startswith(('PyQt6', 'armlab.gui'))])")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.splitlines()[-1] == "LOADED []"


@pytest.mark.parametrize(("argv", "status", "says"), [
    (["tune"], USAGE_ERROR,
     "armlab: tune: the following arguments are required: frame_dir; see armlab tune --help"),
    (["tune", "no_such_folder"], 1, "armlab: no_such_folder is not a frame folder"),
])
def test_a_missing_frame_folder_is_one_line(capsys, argv, status, says):
    code, out, err = run(capsys, *argv)
    assert (code, out) == (status, "")
    assert len(err.splitlines()) == 1 and err.startswith(says) and "Traceback" not in err, err


def test_a_bad_colour_file_is_one_line_before_any_window(frame_dir, tmp_path, capsys):
    colors = tmp_path / "colors.json"
    colors.write_text("{")
    code, out, err = run(capsys, "tune", frame_dir, "--colors", colors)
    assert (code, out) == (1, "") and len(err.splitlines()) == 1
    assert err.startswith(f"armlab: colour file {colors}") and colors.read_text() == "{"


def test_tune_opens_the_tuner_on_the_frame_and_saves_to_the_colour_file(frame_dir, tmp_path, qapp):
    from PyQt6.QtCore import QTimer

    from armlab.gui.color_tuner import ColorTuner

    colors = tmp_path / "colors.json"  # not there yet: the tuner starts from the shipped table
    seen = {}

    def look_and_save():
        try:
            tuners = [w for w in qapp.topLevelWidgets() if isinstance(w, ColorTuner) and w.isVisible()]
            seen["tuners"] = len(tuners)
            tuner = tuners[0]
            seen["path"], seen["calibrated"] = tuner.path, tuner.model.calibration is not None
            seen["status"] = tuner.status.text()
            tuner.save()
            tuner.close()
        finally:
            qapp.quit()

    QTimer.singleShot(0, look_and_save)
    assert main(["tune", str(frame_dir), "--colors", str(colors)]) == 0
    assert seen["tuners"] == 1 and seen["path"] == colors and seen["calibrated"]
    assert "of the frame in range; 0 blocks, 0 other objects" in seen["status"], seen["status"]
    assert colors_to_dict(load_colors(colors)) == colors_to_dict(default_colors())


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="only Linux needs a display named")
def test_without_a_display_tune_says_so_in_one_line(frame_dir, tmp_path, capsys, monkeypatch):
    for name in ("QT_QPA_PLATFORM", "DISPLAY", "WAYLAND_DISPLAY"):
        monkeypatch.delenv(name, raising=False)
    code, out, err = run(capsys, "tune", frame_dir, "--colors", tmp_path / "colors.json")
    assert (code, out) == (1, "") and len(err.splitlines()) == 1
    assert err.startswith("armlab: no display to open the colour tuner on") and not (tmp_path / "colors.json").exists()
