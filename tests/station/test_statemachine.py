"""The state machine on the simulated station: routines, what they say, how they end (the outcome and the
failure that ended them), and an e-stop that acts within 50 ms."""

import dataclasses

import numpy as np

from armlab.board import DEFAULT_BOARD
from armlab.errors import CalibrationError
from armlab.hardware.sim.scenes import make_scene
from armlab.kinematics.geometry import HOME
from armlab.planning.motion import move_to
from armlab.station.routines import RoutineError, Say, Sleep
from armlab.station.statemachine import State
from armlab.station.station import build_simulated_station
from armlab.tasks.basic import (
    CalibrationFailedError,
    InitializeError,
    NoCameraFrameError,
    calibrate_camera,
    go_to_sleep,
    initialize,
)
from armlab.tasks.session import start_up

TORQUE_ENABLE = 64


def drive(station, state, routine):
    status = station.machine.run(state, routine, timeout=60.0)
    assert not station.machine.busy
    return status


def _torque(station, servo_id):
    _, data = station.workcell.chain.servo(servo_id).read(TORQUE_ENABLE, 1)
    return data[0]


def test_initialize_goes_home_and_sleep_rests(station):
    assert "initialised" in drive(station, State.INITIALIZE, initialize(station))
    np.testing.assert_allclose(station.arm.state.positions, HOME, atol=0.03)
    assert station.machine.state == State.IDLE
    assert station.machine.outcome.ok
    assert "asleep" in drive(station, State.SLEEP, go_to_sleep(station))
    assert station.machine.outcome.state == State.SLEEP and station.machine.outcome.ok


def test_a_routine_that_says_something_shows_it_and_goes_on_in_the_same_tick(station):
    machine, went_on = station.machine, []

    def counting():
        yield Say("Counting the blocks")
        went_on.append(machine.status)
        yield Sleep(0.5)
        return "Counted"

    shown = []
    machine.subscribe(lambda state, status: shown.append(status))
    machine.start(State.DETECT, counting(), "Starting")
    machine.tick()
    assert went_on == ["Counting the blocks"] and machine.busy and machine.outcome is None
    while machine.busy:
        station.clock.sleep(0.01)
        machine.tick()
    assert machine.status == "Counted" and machine.outcome.ok
    assert shown == ["Starting", "Counting the blocks", "Counted"]


def test_estop_during_a_move_turns_every_servo_off_within_50_ms(station):
    drive(station, State.INITIALIZE, initialize(station))
    target = np.array([1.2, 0.3, -0.2, 0.4, 0.5])
    machine = station.machine
    machine.start("repeat", move_to(station, target, 0.2), "moving")  # 1.2 rad at 0.2 rad/s: 6 s
    start = station.clock.now()
    while station.clock.now() - start < 1.0 or np.max(np.abs(station.arm.state.velocities)) < 0.1:
        assert station.clock.now() - start < 3.0, "the arm is in the middle of the move"
        machine.tick()
        station.clock.sleep(0.005)
    sent = station.clock.now()
    machine.estop()
    while any(_torque(station, sid) for sid in range(1, 8)):  # the broadcast is on its way to the servos
        assert station.clock.now() - sent < 0.050, "torque still on 50 ms after the e-stop"
        station.clock.sleep(0.0005)
    assert machine.state == State.ESTOP and "EMERGENCY STOP" in machine.status
    assert not machine.busy and machine.outcome.stopped and machine.outcome.state == "repeat"
    stopped_at = station.arm.state.positions
    station.clock.sleep(1.0)
    assert np.max(np.abs(station.arm.state.positions - stopped_at)) < 0.02, "nothing moves after the e-stop"


def test_nothing_but_initialize_runs_after_an_estop(station):
    drive(station, State.INITIALIZE, initialize(station))
    station.machine.estop()
    assert not station.machine.start("repeat", move_to(station, HOME, 1.0), "moving")
    assert station.machine.status == "E-stop is on: initialise the arm first"
    assert station.machine.outcome.stopped and not station.machine.outcome.ok
    assert "initialised" in drive(station, State.INITIALIZE, initialize(station))
    assert all(_torque(station, sid) == 1 for sid in (1, 2, 4, 5, 6))


def test_a_refused_move_reports_why_and_returns_to_idle(station):
    drive(station, State.INITIALIZE, initialize(station))
    status = drive(station, "repeat", move_to(station, [0, 3.0, 0, 0, 0], 1.0))
    error = station.machine.outcome.error
    assert isinstance(error, RoutineError) and "shoulder" in str(error) and "outside its limits" in str(error)
    assert status == f"Repeat failed: {error}"
    assert station.machine.state == State.IDLE


def test_a_crashing_routine_is_reported_not_fatal(station):
    def broken():
        yield Sleep(0.01)
        raise ZeroDivisionError("bad step")

    status = drive(station, "detect", broken())
    assert isinstance(station.machine.outcome.error, ZeroDivisionError)
    assert status == "Internal error in detect: bad step (details in the log)"


def test_calibrate_button_routine_adopts_and_saves(station):
    drive(station, State.INITIALIZE, initialize(station))
    drive(station, State.SLEEP, go_to_sleep(station))
    station.camera.read(timeout=5.0)
    status = drive(station, State.CALIBRATE, calibrate_camera(station))
    assert status.startswith("Calibrated"), status
    assert station.machine.outcome.ok
    assert station.calibration is not None and station.calibration_path.exists()


def test_initialise_with_the_arm_unplugged_ends_in_an_initialise_error(station):
    station.workcell.chain.unplug()
    status = drive(station, State.INITIALIZE, start_up(station))
    error = station.machine.outcome.error
    assert isinstance(error, InitializeError) and status == f"Initialize failed: {error}"
    assert "serial port" in str(error) and station.calibration is None


def test_calibrating_without_a_camera_frame_ends_in_a_no_frame_error(station):
    station.camera.stop()
    assert station.camera.latest() is None
    status = drive(station, State.CALIBRATE, calibrate_camera(station))
    assert isinstance(station.machine.outcome.error, NoCameraFrameError)
    assert status == "Calibrate failed: no camera frame yet — check the camera"
    drive(station, State.INITIALIZE, start_up(station))
    assert isinstance(station.machine.outcome.error, NoCameraFrameError)
    assert station.machine.status == "Initialize failed: the first camera frame timed out after 10.0 s"


def test_start_up_on_a_board_whose_tags_the_camera_cannot_see_ends_in_a_calibration_error(tmp_path):
    """The station's board layout names tags 21–24; the board in front of the camera carries tags 1–4."""
    other_tags = tuple(dataclasses.replace(tag, id=tag.id + 20) for tag in DEFAULT_BOARD.tags)
    station = build_simulated_station(tmp_path, scene=make_scene("pick_n_sort", 1, 0))
    station.board = dataclasses.replace(DEFAULT_BOARD, tags=other_tags)
    try:
        status = drive(station, State.INITIALIZE, start_up(station))
        error = station.machine.outcome.error
        assert isinstance(error, CalibrationFailedError) and status == f"Initialize failed: {error}"
        assert isinstance(error.__cause__, CalibrationError)
        assert station.calibration is None and not station.calibration_path.exists()
    finally:
        station.close()


def test_a_routine_shown_by_its_title_fails_and_is_abandoned_under_that_title(station, caplog):
    caplog.set_level("INFO", "armlab.station.statemachine")
    machine = station.machine
    drive(station, State.INITIALIZE, initialize(station))
    status = machine.run("line_em_up", move_to(station, [0, 3.0, 0, 0, 0], 1.0), timeout=10.0, title="Line 'em up!")
    assert status.startswith("Line 'em up! failed: ") and "shoulder" in status
    caplog.clear()
    assert machine.start("line_em_up", move_to(station, HOME, 0.1), "lining up", title="Line 'em up!")
    assert machine.title == "Line 'em up!" and not caplog.records
    assert machine.start("pick_n_stack", move_to(station, HOME, 0.1), "stacking", title="Pick 'n stack!")
    assert [r.getMessage() for r in caplog.records] == ["Line 'em up! abandoned: Pick 'n stack! started"]
    assert machine.outcome is None and machine.title == "Pick 'n stack!"
    machine.stop()
    assert machine.title == "Idle"
