"""Starting the station window from the command line: ``armlab event NAME --level L --speed F`` opens it with the
event ready at its level and pace, and without a display runs headless saying so once; Ctrl+C (SIGINT) closes
the window as its close button does."""

import json
import logging
import os
import signal
import subprocess
import sys

from gui_helpers import torques
from station_run import run_window

from armlab.hardware.sim.scenes import make_scene


def _kinds(objects):
    return sorted((o.kind, o.color, o.size) for o in objects)


def test_the_event_command_opens_the_window_with_the_event_ready_at_its_level_and_speed(
        qapp, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path))  # the per-user data folder
    seen = {}

    def script(window):
        panel = window.event_panel
        seen.update(level=window.level.currentText(), panel=panel.isVisible(), heading=panel.heading.text(),
                    ready=panel.score_label.text(), start=panel.start_button.isVisible())
        panel.start_button.click()
        seen.update(state=window.machine.state, status=window.status_label.text(), running=panel.running)
        window.close()
        yield

    status, window = run_window(qapp, ["event", "line_em_up", "--level", "3", "--speed", "4", "--seed", "2"], script)
    assert status == 0
    assert seen["level"] == "Level 3" and seen["panel"] and seen["start"]
    assert "Line 'em up!" in seen["heading"] and "level 3" in seen["heading"]
    assert seen["ready"] == "Ready: press Start or the event's button"
    assert seen["state"] == "line_em_up" and "level 3" in seen["status"] and seen["running"]
    station = window.station
    assert station.clock.speed == 4.0
    assert _kinds(station.workcell.world.objects) == _kinds(make_scene("line_em_up", 3, 2))
    assert tmp_path in station.data_dir.parents
    lines = capsys.readouterr().err.splitlines()
    assert [line for line in lines if line.startswith("armlab:")] == [
        "armlab: the window opens with Line 'em up! level 3 ready; press Start in its panel"]


def test_without_a_display_the_event_command_runs_headless_saying_so_once(tmp_path):
    env = {key: value for key, value in os.environ.items()
           if key not in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM")}
    done = subprocess.run([sys.executable, "-m", "armlab", "event", "pick_n_sort", "--level", "1", "--seed", "1"],
                          capture_output=True, text=True, env=env, cwd=tmp_path, timeout=600)
    assert done.returncode == 0, done.stderr
    assert done.stderr.splitlines() == ["armlab: no display to open the station window on; running headless"]
    document = json.loads(done.stdout)
    assert document["status"] == "finished" and document["score"] == document["max_score"]


def test_ctrl_c_closes_the_window_as_its_close_button_does(qapp, tmp_path, caplog):
    caplog.set_level(logging.INFO, "armlab")
    before = signal.getsignal(signal.SIGINT)
    seen = {}

    def script(window):
        window.initialize_arm()
        yield lambda: not window.machine.busy
        seen["torques"] = torques(window.station)
        os.kill(os.getpid(), signal.SIGINT)
        yield lambda: False  # the window closes

    status, window = run_window(qapp, ["--sim", "--data-dir", tmp_path], script)
    assert status == 0
    assert not window.isVisible() and not window.camera_thread.thread.isRunning() and not window.tick_timer.isActive()
    assert "Ctrl+C: closing the station window" in caplog.text
    assert all(seen["torques"][i - 1] for i in (1, 2, 4, 5, 6)) and torques(window.station) == seen["torques"]
    assert signal.getsignal(signal.SIGINT) is before
