"""The state machine on the simulated station: routines, failures, and an e-stop that acts within 50 ms."""

import numpy as np

from armlab.kinematics.geometry import HOME
from armlab.station.routines import Sleep, move_joints
from armlab.station.statemachine import State
from armlab.tasks.basic import calibrate_camera, go_to_sleep, initialize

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
    assert "asleep" in drive(station, State.SLEEP, go_to_sleep(station))


def test_estop_during_a_move_turns_every_servo_off_within_50_ms(station):
    drive(station, State.INITIALIZE, initialize(station))
    target = np.array([1.2, 0.3, -0.2, 0.4, 0.5])
    machine = station.machine
    machine.start("repeat", move_joints(station.control, target, 6.0), "moving")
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
    assert not machine.busy
    stopped_at = station.arm.state.positions
    station.clock.sleep(1.0)
    assert np.max(np.abs(station.arm.state.positions - stopped_at)) < 0.02, "nothing moves after the e-stop"


def test_nothing_but_initialize_runs_after_an_estop(station):
    drive(station, State.INITIALIZE, initialize(station))
    station.machine.estop()
    assert not station.machine.start("repeat", move_joints(station.control, HOME, 1.0), "moving")
    assert "initialise" in station.machine.status.lower()
    assert "initialised" in drive(station, State.INITIALIZE, initialize(station))
    assert all(_torque(station, sid) == 1 for sid in (1, 2, 4, 5, 6))


def test_a_refused_move_reports_why_and_returns_to_idle(station):
    drive(station, State.INITIALIZE, initialize(station))
    status = drive(station, "repeat", move_joints(station.control, [0, 3.0, 0, 0, 0], 2.0))
    assert "failed" in status and "shoulder" in status and "outside its limits" in status
    assert station.machine.state == State.IDLE


def test_a_crashing_routine_is_reported_not_fatal(station):
    def broken():
        yield Sleep(0.01)
        raise ZeroDivisionError("bad step")

    status = drive(station, "detect", broken())
    assert "Internal error in detect" in status and "bad step" in status


def test_calibrate_button_routine_adopts_and_saves(station):
    drive(station, State.INITIALIZE, initialize(station))
    drive(station, State.SLEEP, go_to_sleep(station))
    station.camera.read(timeout=5.0)
    status = drive(station, State.CALIBRATE, calibrate_camera(station))
    assert status.startswith("Calibrated"), status
    assert station.calibration is not None and station.calibration_path.exists()
