"""The RX200 driver keeping the arm safe by itself, through the real dynamixel-sdk on the virtual chain (virtual
time, see conftest): an e-stop that is a state and is retried until every servo confirms it, automatic
reconnection after an unplug, start-up retried as a whole, goals inside the servos' own position limits."""

import numpy as np
import pytest
from conftest import LATENCY_MS

from armlab.errors import HardwareError
from armlab.hardware.arm import ALL_IDS, ARM_IDS, POSITION_LIMITS, RX200Driver
from armlab.hardware.control_table import POSITION_CENTRE, POSITION_RAD_PER_COUNT, radians_to_position
from armlab.hardware.dynamixel import DynamixelBus, PortLostError, ServoError
from armlab.hardware.sim.servos import rx200_chain
from armlab.kinematics.geometry import JOINT_LOWER, JOINT_UPPER, SLEEP
from armlab.station.arm_control import ArmControl

TORQUE_ENABLE = 64
LOSSY_START_SEED = 1
"""A reply-loss seed whose first start-up attempt fails (checked below), so that only a retried start-up passes."""


def torques(chain) -> dict[int, int]:
    """Torque Enable of every servo, as the virtual servos hold it (readable while unplugged too)."""
    return {sid: chain.servo(sid).read(TORQUE_ENABLE, 1)[1][0] for sid in ALL_IDS}


def watch(arm, chain, clock, seconds: float) -> list[tuple[str, dict[int, int]]]:
    """(status, torques) every 10 ms of virtual time for ``seconds``."""
    seen = []
    deadline = clock.now() + seconds
    while clock.now() < deadline:
        seen.append((arm.status, torques(chain)))
        clock.sleep(0.01)
    return seen


def test_estop_with_a_silent_servo_is_retried_until_it_confirms(arm, chain, clock, wait_for):
    arm.next_state()
    chain.servo(4).set_responsive(False)
    arm.estop()  # does not raise, though servo 4 cannot confirm
    assert arm.estopped and "e-stopped: torque off confirmed by 0 of 7 servos; retrying every servo" in arm.status
    assert wait_for(lambda: arm.estop_progress.pending == (4,), timeout=1.0)
    assert arm.status == "e-stopped: torque off confirmed by 6 of 7 servos; retrying servo 4 (elbow)"
    seen = watch(arm, chain, clock, 1.5)
    assert all(status == arm.status and torque[4] == 1 for status, torque in seen)  # servo 4 still holds
    assert all(not any(torque[sid] for sid in ALL_IDS if sid != 4) for _, torque in seen)
    with pytest.raises(HardwareError, match="e-stopped"):
        arm.set_positions(SLEEP, 2.0, 0.3)

    chain.servo(4).set_responsive(True)
    assert wait_for(lambda: arm.estop_progress.pending == (), timeout=2.0)
    assert torques(chain) == {sid: 0 for sid in ALL_IDS}
    assert arm.status == "e-stopped: torque off confirmed by all 7 servos; turn torque on to resume"
    arm.torque_on()
    assert torques(chain) == {sid: 1 for sid in ALL_IDS} and not arm.estopped and arm.status == "ok"


def test_the_virtual_chain_can_make_a_servo_miss_sync_writes(chain, clock):
    with DynamixelBus(chain.port_name, latency_ms=LATENCY_MS, clock=clock) as bus:
        for sid in ALL_IDS:
            bus.write(sid, "Torque_Enable", 1)
        chain.miss_sync_writes(4)
        bus.sync_write("Torque_Enable", {sid: 0 for sid in ALL_IDS})
        bus.ping(1)  # the line has been read up to here
        assert torques(chain) == {**{sid: 0 for sid in ALL_IDS}, 4: 1}
        bus.write(4, "Torque_Enable", 0)  # direct writes reach it
        bus.sync_write("Torque_Enable", {4: 1})  # the fault was used up by one packet
        bus.ping(1)
        assert torques(chain)[4] == 1


def test_a_servo_that_misses_every_broadcast_still_gets_the_torque_off(arm, chain, wait_for):
    arm.next_state()
    chain.miss_sync_writes(4, count=1000)
    arm.estop()
    assert wait_for(lambda: arm.estop_progress.pending == (), timeout=1.0)
    assert torques(chain) == {sid: 0 for sid in ALL_IDS}
    assert arm.status.startswith("e-stopped: torque off confirmed by all 7 servos")


def test_estop_while_unplugged_keeps_the_torque_off_through_the_automatic_reconnect(arm, chain, clock, wait_for):
    arm.next_state()
    chain.unplug()
    assert wait_for(lambda: arm.bus.lost, timeout=1.0)
    arm.estop()  # the port is gone: nothing can be sent, and it does not raise
    status = arm.status
    assert status.startswith("e-stopped: torque off confirmed by 0 of 7 servos; retrying every servo; serial port ")
    assert "lost — the simulated chain's port was closed; reconnecting every 1 s" in status
    assert torques(chain) == {sid: 1 for sid in ALL_IDS}
    clock.sleep(2.5)
    assert "(2 tried)" in arm.status
    with pytest.raises(PortLostError, match="command refused: serial port .* lost .* reconnecting every 1 s"):
        arm.torque_on()

    chain.replug()  # nobody calls reconnect(): the driver does
    assert wait_for(lambda: arm.estop_progress.pending == (), timeout=2.0)
    seen = watch(arm, chain, clock, 1.0)
    assert all(torque == {sid: 0 for sid in ALL_IDS} for _, torque in seen)
    assert arm.status == "e-stopped: torque off confirmed by all 7 servos; turn torque on to resume"
    with pytest.raises(HardwareError, match="e-stopped"):
        arm.set_positions(SLEEP, 2.0, 0.3)
    arm.torque_on()
    assert torques(chain) == {sid: 1 for sid in ALL_IDS}


def test_a_torque_on_asked_for_before_an_estop_never_ends_it(arm, chain, wait_for):
    """The worker has taken up the torque on (it waits for the driver) when the e-stop comes: it is cancelled."""
    control = ArmControl(arm)
    try:
        arm.torque_off()
        with arm._command_lock:  # the worker takes the command up and waits here
            command = control.torque(True)
            assert wait_for(lambda: not control._queue, timeout=1.0)
            arm.estop()
        assert wait_for(lambda: command.done, timeout=1.0)
        assert "cancelled: the emergency stop was pressed after it was asked for" in command.error
        assert arm.estopped and wait_for(lambda: arm.estop_progress.pending == (), timeout=1.0)
        assert torques(chain) == {sid: 0 for sid in ALL_IDS}
        later = control.torque(True)  # asked for after the e-stop: it ends it
        assert wait_for(lambda: later.done, timeout=1.0) and not later.error
        assert not arm.estopped and torques(chain) == {sid: 1 for sid in ALL_IDS}
    finally:
        control.close()


def test_after_an_unplug_the_driver_reconnects_by_itself_and_restores_the_torque(arm, chain, clock, wait_for):
    arm.set_positions([0.0, -1.6, 1.4, 0.6, 0.0], 2.0, 0.3)
    clock.sleep(2.5)
    chain.unplug()
    assert wait_for(lambda: "reconnecting every 1 s" in arm.status, timeout=1.0)
    clock.sleep(1.5)
    chain.replug()
    assert wait_for(lambda: arm.status == "ok", timeout=2.0)
    stale = arm.state
    assert arm.next_state().seq > stale.seq
    assert torques(chain) == {sid: 1 for sid in ALL_IDS}
    assert arm.bus.read(2, "Profile_Velocity") == 2000  # RAM restored as it was
    arm.set_positions(SLEEP, 2.0, 0.3)
    clock.sleep(2.5)
    np.testing.assert_allclose(arm.state.positions, SLEEP, atol=0.005)


def test_goals_at_the_joint_limits_stay_inside_the_servos_position_limits(arm, chain, clock):
    shoulder_counts = POSITION_CENTRE + JOINT_UPPER[1] / POSITION_RAD_PER_COUNT
    assert round(shoulder_counts) == POSITION_LIMITS[2][1] + 1  # plain rounding would be refused by the servo
    assert radians_to_position(JOINT_UPPER[1], *POSITION_LIMITS[2]) == POSITION_LIMITS[2][1]

    goal = np.array([JOINT_UPPER[0], JOINT_UPPER[1], 0.0, 0.0, JOINT_LOWER[4]])
    arm.set_positions(goal, 4.0, 0.5)
    goals = {sid: arm.bus.read(sid, "Goal_Position") for sid in ARM_IDS}
    assert goals == {1: 4095, 2: 3333, 4: 2048, 5: 2048, 6: 0}  # waist and shoulder at their Max Position Limit
    clock.sleep(4.5)
    np.testing.assert_allclose(arm.state.positions, goal, atol=2 * POSITION_RAD_PER_COUNT)  # the servos took them


def test_start_up_is_retried_as_a_whole_under_reply_loss(clock):
    for attempts in (1, 3):
        with rx200_chain(clock) as chain:
            chain.set_reply_faults(drop=0.10, seed=LOSSY_START_SEED)
            arm = RX200Driver(chain.port_name, clock, latency_ms=LATENCY_MS, start_attempts=attempts)
            if attempts == 1:
                with pytest.raises(ServoError, match="failed after 3 attempts"):
                    arm.start()
                continue
            with arm.start():
                chain.set_reply_faults(drop=0.0)
                assert torques(chain) == {sid: 1 for sid in ALL_IDS}
                assert arm.bus.read(7, "Operating_Mode") == 16 and arm.bus.read(3, "Homing_Offset") == -6
                assert arm.status == "ok"


def test_start_up_names_the_last_failure_when_every_attempt_fails(chain, clock):
    chain.servo(4).set_responsive(False)
    with pytest.raises(ServoError, match=r"RX200 start-up failed 3 times in a row; the last time: servo 4 \(elbow\): "
                                         r"ping failed after 3 attempts") as failure:
        RX200Driver(chain.port_name, clock, latency_ms=LATENCY_MS).start()
    assert (failure.value.servo_id, failure.value.joint) == (4, "elbow")
