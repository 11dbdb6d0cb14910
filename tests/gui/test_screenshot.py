"""``armlab --sim --screenshot FILE [--size WxH] [--view NAME] [--event NAME:LEVEL]``: the window offscreen,
initialised and calibrated, a few frames in the Blocks view with detection on, saved at the size asked for with
the Events group in view; its mistakes are one ``armlab: …`` line."""

import pytest
from PyQt6.QtCore import QPoint, QRect, QSize
from PyQt6.QtGui import QImage
from station_run import run_window

from armlab.cli.arguments import USAGE_ERROR
from armlab.cli.main import main


def test_the_screenshot_at_1280_by_800_shows_the_events_group(qapp, tmp_path):
    picture = tmp_path / "shots" / "station.png"
    seen = {}

    def script(window):
        yield lambda: window.size() == QSize(1280, 800)
        events = window.events_group
        yield lambda: window.station.calibration is not None
        seen["events"] = QRect(events.mapTo(window, QPoint(0, 0)), events.size())
        seen["in view"] = events.visibleRegion().boundingRect() == events.rect()

    argv = ["--sim", "--screenshot", picture, "--size", "1280x800", "--scene", "pick_n_sort:1",
            "--data-dir", tmp_path / "data"]
    status, window = run_window(qapp, argv, script)
    assert status == 0
    image = QImage(str(picture))
    assert (image.width(), image.height()) == (1280, 800)
    assert QRect(0, 0, 1280, 800).contains(seen["events"]) and seen["in view"]
    assert window.worker.view == "Blocks" and window.buttons["Detect blocks"].isChecked()
    assert window.detection.latest.blocks is not None and "blocks found" in window.status_label.text()


@pytest.mark.parametrize(("argv", "message"), [
    (["--screenshot", "x.png"], "armlab: --screenshot drives the arm by itself, so it runs on the simulated "
                                "workcell only: add --sim"),
    (["--sim", "--size", "800x600"], "armlab: --size and --view are options of --screenshot"),
    (["--sim", "--screenshot", "x.png", "--view", "nope"], "armlab: --view 'nope': choose one of Video, Depth, "
                                                           "Tags, Grid, Bird's-eye, Blocks"),
    (["--sim", "--screenshot", "x.png", "--event", "to_the_sky:2"], "armlab: event to_the_sky has level 1, not 2; "
                                                                    "choose --level from them"),
])
def test_screenshot_mistakes_are_one_line(capsys, tmp_path, argv, message):
    assert main(argv + ["--data-dir", str(tmp_path)]) == 1
    captured = capsys.readouterr()
    assert (captured.out, captured.err.splitlines()) == ("", [message])
    assert not (tmp_path / "x.png").exists()


def test_a_size_that_is_not_a_size_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--sim", "--screenshot", "x.png", "--size", "1280"])
    assert exit_.value.code == USAGE_ERROR
    assert capsys.readouterr().err.startswith("armlab: argument --size: '1280' is not a window size")


def test_a_window_too_small_for_its_controls_is_refused(qapp, tmp_path, capsys):
    picture = tmp_path / "small.png"
    def idle(window):
        yield from ()

    status, _ = run_window(qapp, ["--sim", "--screenshot", picture, "--size", "640x480", "--data-dir", tmp_path], idle)
    assert status == 1
    lines = [line for line in capsys.readouterr().err.splitlines() if line.startswith("armlab:")]
    assert len(lines) == 1 and lines[0].startswith("armlab: the screenshot could not be taken: the window cannot be "
                                                   "640×480: it needs at least "), lines
    assert not picture.exists()
