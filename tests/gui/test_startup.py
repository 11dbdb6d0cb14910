"""Start-up choices (hardware or simulation), the command line, and the desktop launcher."""

import configparser
import os
import shlex
import subprocess
import sys
import time

import pytest

from armlab.cli.main import build_parser, main
from armlab.errors import ArmLabError
from armlab.gui.launcher import ENTRY_NAME, exec_quote, install_launcher
from armlab.station.start_plan import parse_scene, plan_start


def test_auto_mode_uses_hardware_only_when_arm_and_camera_are_found():
    both = plan_start(False, None, None, find_port=lambda: ["/dev/ttyUSB0"], find_camera=lambda: "123")
    assert not both.simulated and both.port == "/dev/ttyUSB0" and "Hardware found" in both.note
    no_camera = plan_start(False, None, None, find_port=lambda: ["/dev/ttyUSB0"], find_camera=lambda: "")
    assert no_camera.simulated and "no RealSense camera" in no_camera.note
    nothing = plan_start(False, None, None, find_port=list, find_camera=lambda: "")
    assert nothing.simulated and "no U2D2 adapter and no RealSense camera" in nothing.note
    recording = plan_start(False, None, "session.db3", find_port=lambda: ["/dev/ttyDXL"], find_camera=lambda: "")
    assert not recording.simulated and recording.camera == "session.db3"


def test_flags_choose_explicitly():
    assert plan_start(True, None, None).simulated
    chosen = plan_start(False, "/dev/ttyDXL", "0123")
    assert (chosen.simulated, chosen.port, chosen.camera) == (False, "/dev/ttyDXL", "0123")
    args = build_parser().parse_args(["--sim", "--scene", "line_em_up:2", "--seed", "3", "--data-dir", "d"])
    assert (args.sim, args.scene, args.seed, args.data_dir) == (True, "line_em_up:2", 3, "d")
    with pytest.raises(SystemExit):
        build_parser().parse_args(["--sim", "--port", "/dev/ttyDXL"])
    assert main(["--sim", "--camera", "x.db3"]) == 1


def test_scene_names_carry_an_optional_level():
    assert parse_scene("stack_em_high:3") == ("stack_em_high", 3)
    assert parse_scene("checkpoint") == ("checkpoint", 1)
    with pytest.raises(ArmLabError, match="level"):
        parse_scene("line_em_up:two")


def test_exec_arguments_are_quoted_as_the_desktop_entry_spec_asks():
    assert exec_quote("/opt/armlab/start") == "/opt/armlab/start"
    assert exec_quote("/home/a b/start") == '"/home/a b/start"'
    assert exec_quote("/x/$HOME") == '"/x/\\\\$HOME"'
    assert exec_quote("/x/100%") == '"/x/100%%"'


def test_install_launcher_writes_a_desktop_entry_to_both_folders(tmp_path, capsys):
    apps, desktop = tmp_path / "applications", tmp_path / "Desktop"
    assert main(["install-launcher", "--applications-dir", str(apps), "--desktop-dir", str(desktop)]) == 0
    assert str(apps / ENTRY_NAME) in capsys.readouterr().out
    for folder in (apps, desktop):
        entry = configparser.ConfigParser(interpolation=None)
        entry.read(folder / ENTRY_NAME)
        section = entry["Desktop Entry"]
        assert section["Type"] == "Application" and section["Name"] == "ArmLab Station"
        command, *arguments = shlex.split(section["Exec"])
        assert arguments == ["--from-launcher"]
        assert os.path.isabs(command) and os.access(command, os.X_OK)
        assert os.path.isfile(section["Icon"]) and section["Icon"].endswith(".svg")
        assert os.access(folder / ENTRY_NAME, os.X_OK)
    assert install_launcher(apps, desktop) == [apps / ENTRY_NAME, desktop / ENTRY_NAME]


def test_armlab_without_hardware_opens_the_window_on_the_simulated_workcell(tmp_path):
    """``armlab`` (auto mode) in its own process: it says why it runs the simulation and shows frames."""
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    command = [sys.executable, "-m", "armlab", "--data-dir", str(tmp_path), "--scene", "line_em_up:1"]
    process = subprocess.Popen(command, stderr=subprocess.PIPE, text=True, env=env)
    lines = []
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not any("[idle] Simulation: no U2D2 adapter" in x for x in lines):
            line = process.stderr.readline()
            if not line:
                break
            lines.append(line)
    finally:
        process.terminate()
        process.wait(10)
    assert any("[idle] Simulation: no U2D2 adapter" in x and "built-in workcell" in x for x in lines), lines


def test_the_default_data_folder_is_the_applications_own(qapp):
    from armlab.gui.startup import APP_NAME, default_data_dir

    qapp.setApplicationName(APP_NAME)
    assert default_data_dir().name == APP_NAME


def test_doctor_names_a_missing_port_and_fails(tmp_path, capsys):
    assert main(["doctor", "--port", str(tmp_path / "ttyNONE")]) == 1
    out = capsys.readouterr().out
    assert "ttyNONE does not exist" in out and "pyrealsense2" in out


def test_no_display_is_a_clear_message():
    from armlab.gui.startup import display_problem

    assert "no display" in display_problem({}, "linux")
    assert display_problem({"DISPLAY": ":0"}, "linux") == ""
    assert display_problem({"QT_QPA_PLATFORM": "offscreen"}, "linux") == ""
    assert display_problem({}, "win32") == ""
