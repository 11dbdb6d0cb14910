"""Starting the station window: choose hardware or the simulated workcell, build the station, run Qt.

Auto mode uses the hardware when a U2D2 (USB 0403:6014) and a RealSense (or ``--camera``) are found, and
otherwise the simulated workcell, saying which and why in the status line and the log.
"""

from __future__ import annotations

import logging
import os
import sys
from dataclasses import dataclass
from pathlib import Path

from armlab.errors import ArmLabError

log = logging.getLogger("armlab.station")

APP_NAME = "ArmLab Station"


@dataclass(frozen=True)
class Plan:
    """How to start: ``simulated`` or the arm's ``port`` and the ``camera`` source, and why (``note``)."""

    simulated: bool
    port: str | None
    camera: str | None
    note: str


def parse_scene(text: str) -> tuple[str, int]:
    """"NAME[:LEVEL]" → (name, level); the level defaults to 1."""
    name, _, level = text.partition(":")
    try:
        return name, int(level) if level else 1
    except ValueError:
        raise ArmLabError(f"--scene {text!r}: the level after ':' must be a number, e.g. pick_n_sort:2") from None


def find_realsense() -> str:
    """Serial of the first RealSense found, '' when none (or pyrealsense2 cannot load)."""
    from armlab.hardware.realsense import list_devices

    try:
        devices = list_devices()
    except ArmLabError as error:
        log.info("no RealSense: %s", error)
        return ""
    return devices[0].serial if devices else ""


def plan_start(sim: bool, port: str | None, camera: str | None, find_port=None, find_camera=None) -> Plan:
    """The start plan for the command-line choices; ``find_port``/``find_camera`` look for the hardware."""
    if sim:
        return Plan(True, None, None, "Simulation (--sim): the built-in workcell")
    if port:
        return Plan(False, port, camera, f"Hardware: arm on {port}, camera {camera or 'first RealSense'}")
    if find_port is None:
        from armlab.hardware.doctor import find_u2d2

        find_port = find_u2d2
    adapters = find_port()
    serial = camera or (find_camera or find_realsense)()
    if adapters and serial:
        return Plan(False, adapters[0], camera, f"Hardware found: arm on {adapters[0]}, camera {serial}")
    missing = [what for what, found in (("no U2D2 adapter", adapters), ("no RealSense camera", serial)) if not found]
    return Plan(True, None, None, f"Simulation: {' and '.join(missing)} found, so the built-in workcell runs "
                                  "(run `armlab doctor` to check the hardware)")


def build_station(plan: Plan, data_dir: Path, scene: str, seed: int, board: str | None = None,
                  ideal_camera: bool = False, pace: float = 1.0):
    """The Station the plan asks for, on the board ``board`` names (or the one the data folder remembers); a
    simulated one's camera renders cleanly with ``ideal_camera`` and its clock runs ``pace`` simulated seconds per
    real second."""
    from armlab.station.station import build_hardware_station, build_simulated_station, choose_board

    layout, note = choose_board(data_dir, board)
    log.info("%s", note)
    if not plan.simulated:
        return build_hardware_station(data_dir, plan.port, plan.camera, board=layout)
    from armlab.hardware.sim.scenes import make_scene

    name, level = parse_scene(scene)
    try:
        objects = make_scene(name, level, seed)
    except ValueError as error:
        raise ArmLabError(f"--scene: {error}") from None
    return build_simulated_station(data_dir, scene=objects, seed=seed, pace=pace, board=layout,
                                   ideal_camera=ideal_camera)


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
    """Open the station window for parsed command-line ``args``; returns the exit status."""
    from PyQt6.QtGui import QIcon
    from PyQt6.QtWidgets import QApplication, QMessageBox

    from armlab.gui.launcher import ICON
    from armlab.gui.main_window import MainWindow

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
        station = build_station(plan, data_dir, args.scene, args.seed, getattr(args, "board", None),
                                getattr(args, "ideal_camera", False), getattr(args, "pace", 1.0))
    except ArmLabError as error:
        log.error("the station could not start: %s", error)
        QMessageBox.critical(None, APP_NAME, f"The station could not start:\n\n{error}")
        return 1
    window = MainWindow(station, plan.note)
    window.show()
    try:
        return app.exec()
    finally:
        window.shutdown()
        station.close()
