"""The station's state machine shows what the arm's own thread does by itself: an e-stop's confirmations arriving,
a lost serial port being reconnected, and its return (simulated station, simulated time)."""

from armlab.station.statemachine import State
from armlab.tasks.basic import InitializeError, initialize

TORQUE_ENABLE = 64


def torques(station) -> list[int]:
    return [station.workcell.chain.servo(sid).read(TORQUE_ENABLE, 1)[1][0] for sid in range(1, 8)]


def tick_until(station, text: str, timeout: float) -> str:
    """Tick the state machine every 10 ms of clock time until its status contains ``text``; returns the status."""
    machine, deadline = station.machine, station.clock.now() + timeout
    while text not in machine.status:
        assert station.clock.now() < deadline, f"no {text!r} within {timeout} s; status: {machine.status}"
        machine.tick()
        station.clock.sleep(0.01)
    return machine.status


def test_estop_returns_at_once_and_its_status_follows_the_confirmations(station):
    machine, clock = station.machine, station.clock
    station.workcell.chain.servo(4).set_responsive(False)
    called = clock.now()
    machine.estop()  # servo 4 cannot confirm; this neither raises nor waits for it
    assert clock.now() - called < 0.005
    assert machine.state == State.ESTOP
    assert machine.status.startswith("EMERGENCY STOP — torque off confirmed by 0 of 7 servos; retrying every servo")
    status = tick_until(station, "confirmed by 6 of 7 servos", timeout=1.0)
    assert status == ("EMERGENCY STOP — torque off confirmed by 6 of 7 servos; retrying servo 4 (elbow); support the "
                      "arm, then Initialize to continue")
    assert torques(station)[3] == 1

    station.workcell.chain.servo(4).set_responsive(True)
    tick_until(station, "confirmed by all 7 servos", timeout=2.0)
    assert torques(station) == [0] * 7 and machine.state == State.ESTOP
    assert "initialised" in machine.run(State.INITIALIZE, initialize(station), timeout=30.0)
    assert torques(station) == [1] * 7


def test_the_station_reconnects_the_arm_by_itself_and_initialize_works_again(station):
    machine, chain = station.machine, station.workcell.chain
    chain.unplug()
    status = tick_until(station, "reconnecting every 1 s", timeout=1.0)
    assert status.startswith("Arm: serial port ") and "lost — the simulated chain's port was closed" in status
    failed = machine.run(State.INITIALIZE, initialize(station), timeout=30.0)
    assert isinstance(machine.outcome.error, InitializeError)
    assert failed.startswith("Initialize failed: command refused: serial port ") and "reconnecting" in failed

    chain.replug()  # nobody calls reconnect()
    tick_until(station, "Arm reconnected", timeout=2.0)
    assert station.arm.status == "ok"
    assert "initialised" in machine.run(State.INITIALIZE, initialize(station), timeout=30.0)
    assert torques(station) == [1] * 7
