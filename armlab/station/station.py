"""The station's parts, built once at start-up: the arm, its control thread, the camera, the state machine,
the calibration in force, block perception, the planner, and — in simulation — the workcell they run on.

``build_simulated_station`` starts the built-in workcell (virtual servos over a pty, the world, the rendered
camera) and drives it through the same driver and camera interface as the hardware; ``build_hardware_station``
opens a U2D2 port and a RealSense (or a recording).
"""

from __future__ import annotations

import logging
from concurrent.futures import Executor, Future
from dataclasses import dataclass, field
from pathlib import Path

from armlab.board import DEFAULT_BOARD, BoardLayout, board_to_dict, load_board
from armlab.clock import Clock, WallClock
from armlab.errors import ArmLabError
from armlab.files import write_json_atomic
from armlab.hardware.arm import RX200Driver
from armlab.hardware.camera import Camera
from armlab.planning.planner import Planner, PlannerParts
from armlab.station.arm_control import ArmControl
from armlab.station.perception import COLORS_FILE, Perception
from armlab.station.statemachine import StateMachine
from armlab.vision.calibration import Calibration, load_calibration, save_calibration

log = logging.getLogger(__name__)

CALIBRATION_FILE = "calibration.json"
BOARD_FILE = "board.json"
"""The station's board layout, in its data folder (chosen with ``armlab --board``; the lab's when absent)."""


@dataclass
class Station:
    """Everything the state machine and the GUI work with. ``workcell`` is None on real hardware."""

    clock: Clock
    arm: RX200Driver
    control: ArmControl
    camera: Camera
    machine: StateMachine
    data_dir: Path
    workcell: object | None = None
    calibration: Calibration | None = None
    calibration_note: str = ""
    board: BoardLayout = DEFAULT_BOARD
    jobs: Executor | None = None
    """Two workers for slow work, made on the station's clock when the station is assembled."""
    perception: Perception = field(init=False)
    """Block detection with the station's board and colour table, on the calibration in force."""
    planner: Planner = field(init=False)
    """The station's pick and place (click to grab and place), keeping what it holds and has learned."""

    def __post_init__(self):
        if self.jobs is None:
            self.jobs = self.clock.executor(2, "job")
        self.perception = Perception(lambda: self.calibration, self.data_dir / COLORS_FILE, self.board)
        self.planner = Planner(PlannerParts.of(self))

    @property
    def simulated(self) -> bool:
        return self.workcell is not None

    @property
    def calibration_path(self) -> Path:
        return self.data_dir / CALIBRATION_FILE

    @property
    def start_note(self) -> str:
        """What the station loaded at start-up (calibration, colour table), for its user."""
        return f"{self.calibration_note}; {self.perception.colors_note}"

    def run_job(self, function, *args) -> Future:
        """Run slow work (calibration, detection, file I/O) off the caller's thread."""
        return self.jobs.submit(function, *args)

    def adopt_calibration(self, calibration: Calibration) -> None:
        """Put a new calibration in force and save it (atomically) for the next start."""
        self.calibration = calibration
        save_calibration(self.calibration_path, calibration)

    def load_saved_calibration(self) -> None:
        """Load the saved calibration if there is one; a bad file is reported in ``calibration_note`` and the log,
        left as it is, and the station starts uncalibrated."""
        if not self.calibration_path.exists():
            self.calibration_note = "not calibrated yet: press Calibrate"
            return
        try:
            self.calibration = load_calibration(self.calibration_path)
            self.calibration_note = f"calibration of {self.calibration.created} loaded"
        except ArmLabError as error:
            self.calibration_note = f"not calibrated: {error}"
            log.warning("%s", self.calibration_note)

    def close(self) -> None:
        """Stop everything in reverse order of start; safe to call twice."""
        self.machine.stop("Closing")
        self.jobs.shutdown(wait=False, cancel_futures=True)
        self.control.close()
        for part in (self.camera, self.arm):
            try:
                part.stop()
            except Exception:
                log.exception("stopping %s", part)
        if self.workcell is not None:
            self.workcell.stop()
            self.clock.close()


def choose_board(data_dir, name_or_path: str | None = None) -> tuple[BoardLayout, str]:
    """The station's board and a note for its user: ``name_or_path`` (a shipped layout's name or a layout file),
    remembered in the data folder for the next start; else the one remembered there; else the lab's. A bad
    remembered file is reported and the lab's board used; a bad ``name_or_path`` raises BadFileError."""
    path = Path(data_dir) / BOARD_FILE
    if name_or_path:
        board = load_board(name_or_path)
        write_json_atomic(path, board_to_dict(board))
        return board, f"board {board.name} chosen and remembered"
    if not path.exists():
        return DEFAULT_BOARD, f"board {DEFAULT_BOARD.name}"
    try:
        board = load_board(path)
    except ArmLabError as error:
        return DEFAULT_BOARD, f"{error}; using the {DEFAULT_BOARD.name} board"
    return board, f"board {board.name} (remembered)"


def _assemble(clock, arm, camera, data_dir, workcell=None, board: BoardLayout = DEFAULT_BOARD) -> Station:
    control = ArmControl(arm)
    station = Station(clock=clock, arm=arm, control=control, camera=camera,
                      machine=StateMachine(control, clock), data_dir=Path(data_dir), workcell=workcell, board=board)
    station.load_saved_calibration()
    station.perception.load_saved_colors()
    return station


def build_simulated_station(data_dir, scene=(), seed: int = 0, pace: float | None = None, imperfections=None,
                            ideal_camera: bool = False, board: BoardLayout = DEFAULT_BOARD) -> Station:
    """A station on the built-in workcell holding ``scene`` (SimObjects), on a ``SimClock`` made here (the calling
    thread takes part in it): at most ``pace`` simulated seconds per real second, or as fast as it goes (None).
    Its camera shows a real station's look drawn by ``seed`` (``StationLook.sample``), or with ``ideal_camera``
    the simulator's clean rendering."""
    from armlab.hardware.sim.camera import SimCamera
    from armlab.hardware.sim.station_look import StationLook
    from armlab.hardware.sim.workcell import Workcell
    from armlab.sim_clock import SimClock

    clock = SimClock(pace)
    workcell = Workcell(clock=clock, scene=scene, imperfections=imperfections, seed=seed, board=board).start()
    try:
        arm = RX200Driver(workcell.port_name, clock).start()
    except BaseException:
        workcell.stop()
        raise
    camera = SimCamera(workcell, seed=seed, look=StationLook.ideal() if ideal_camera else None)
    camera.start()
    return _assemble(clock, arm, camera, data_dir, workcell, board)


def build_hardware_station(data_dir, port: str, camera_source: str | None = None,
                           board: BoardLayout = DEFAULT_BOARD) -> Station:
    """A station on a real RX200 at ``port`` and a RealSense (first found, by serial, or a .db3 recording)."""
    from armlab.hardware.realsense import RealSenseCamera, RealSensePlayback

    clock = WallClock()
    if camera_source and camera_source.endswith(".db3"):
        camera = RealSensePlayback(camera_source, real_time=True, loop=True)
    else:
        camera = RealSenseCamera(serial=camera_source, clock=clock)
    camera.start()
    try:
        arm = RX200Driver(port, clock).start()
    except BaseException:
        camera.stop()
        raise
    return _assemble(clock, arm, camera, data_dir, board=board)
