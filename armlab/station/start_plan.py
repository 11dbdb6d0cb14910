"""The start-up choice: the hardware or the simulated workcell, and the station built for it (no Qt).

Auto mode uses the hardware when a U2D2 (USB 0403:6014) and a RealSense (or ``--camera``) are found, and
otherwise the simulated workcell; the plan's ``note`` says which and why. Imports of the hardware, the station
and the simulator are deferred, so that building the command line stays light.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

from armlab.errors import ArmLabError

log = logging.getLogger(__name__)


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
