"""Starting the station window: the start-up choice (``station.start_plan``: hardware or the simulated
workcell), the station built for it, and Qt; the choice and why go into the status line and the log. An event
asked for is shown ready in the window; with a screenshot asked for, the window is driven to the point to
picture (``gui.screenshot``), saved and closed. Ctrl+C in the terminal closes the window as its close button does.
"""

from __future__ import annotations

import logging
import os
import signal
import sys
from pathlib import Path

from armlab.errors import ArmLabError
from armlab.station.start_plan import build_station, parse_scene, plan_start

log = logging.getLogger("armlab.station")

APP_NAME = "ArmLab Station"
SIGNAL_POLL_MS = 200
"""How often (ms) the Qt event loop hands control to Python, so that Ctrl+C is seen."""


def default_data_dir() -> Path:
    """The per-user data folder Qt reports for the application (created if needed)."""
    from PyQt6.QtCore import QStandardPaths

    return Path(QStandardPaths.writableLocation(QStandardPaths.StandardLocation.AppDataLocation))


def _report_unexpected(kind, error, traceback) -> None:
    """sys.excepthook for the GUI: log a bug in a slot instead of letting PyQt abort the station."""
    log.error("Unexpected error (the station goes on; details follow): %s", error,
              exc_info=(kind, error, traceback))


def display_problem(environ, platform: str) -> str:
    """Why the window cannot open here (no desktop session on Linux), or '' when it can."""
    if platform.startswith("linux") and not environ.get("QT_QPA_PLATFORM") and not (
        environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY")
    ):
        return ("no display to open the station window on: start it from a desktop session (or over ssh -X); "
                "the command-line tools (armlab --help) work without one")
    return ""


def run(args) -> int:
    """Open the station window for parsed command-line ``args`` (the station's options, ``pace``, and ``event``
    "NAME:LEVEL" or None, ``screenshot`` a path or None with its ``size`` and ``view``); returns the exit status.
    A screenshot run that cannot get to its picture raises ArmLabError."""
    from PyQt6.QtCore import QTimer
    from PyQt6.QtGui import QIcon
    from PyQt6.QtWidgets import QApplication, QMessageBox

    from armlab.gui.launcher import ICON
    from armlab.gui.main_window import MainWindow
    from armlab.gui.screenshot import Screenshot

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    problem = display_problem(os.environ, sys.platform)
    if problem:
        raise ArmLabError(problem)
    sys.excepthook = _report_unexpected
    app = QApplication.instance() or QApplication(sys.argv[:1])
    app.setApplicationName(APP_NAME)
    app.setWindowIcon(QIcon(str(ICON)))
    data_dir = Path(args.data_dir) if args.data_dir else default_data_dir()
    data_dir.mkdir(parents=True, exist_ok=True)
    plan = plan_start(args.sim, args.port, args.camera)
    log.info("%s; data in %s", plan.note, data_dir)
    try:
        station = build_station(plan, data_dir, args.scene, args.seed, args.board, args.ideal_camera, args.pace)
    except ArmLabError as error:
        log.error("the station could not start: %s", error)
        if args.screenshot:
            raise
        QMessageBox.critical(None, APP_NAME, f"The station could not start:\n\n{error}")
        return 1
    window = MainWindow(station, plan.note, args.seed if plan.simulated else None)
    event = parse_scene(args.event) if args.event else None
    if event:
        window.prepare_event(*event)
    shot = Screenshot(window, args.screenshot, args.size, args.view, event) if args.screenshot else None
    window.show()
    previous_handler = signal.signal(signal.SIGINT, lambda *_: _close_on_interrupt(app, window))
    wake = QTimer()
    wake.timeout.connect(lambda: None)
    wake.start(SIGNAL_POLL_MS)
    try:
        if shot:
            shot.start()
        status = app.exec()
    finally:
        wake.stop()
        signal.signal(signal.SIGINT, previous_handler)
        window.shutdown()
        station.close()
    if shot and shot.error:
        raise ArmLabError(shot.error)
    return status


def _close_on_interrupt(app, window) -> None:
    """Ctrl+C: close the window as its close button does, and leave the event loop."""
    log.info("Ctrl+C: closing the station window")
    window.close()
    app.quit()
