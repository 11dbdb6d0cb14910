"""The RX200 driver through the real dynamixel-sdk against the virtual chain (virtual time, see conftest)."""

import threading

import numpy as np
import pytest
from conftest import LATENCY_MS

from armlab.errors import HardwareError, UnreachableError
from armlab.hardware.arm import ALL_IDS, ARM_IDS, JOINT_STATE_REGISTERS, JOINT_STATE_SPARE_BYTES, RX200Driver
from armlab.hardware.dynamixel import PortLostError, ServoError
from armlab.hardware.sim.servos import rx200_chain
from armlab.kinematics.geometry import SLEEP
from armlab.kinematics.gripper import MAX_OPENING, MIN_OPENING, angle_from_opening

RUNTIME_REGISTERS = ("Operating_Mode", "Drive_Mode", "Profile_Velocity", "Profile_Acceleration")
# rx200.md §1.4: ID → Operating_Mode, Drive_Mode, Profile_Velocity, Profile_Acceleration.
EXPECTED_RUNTIME = {
    1: (3, 4, 2000, 300),
    2: (3, 4, 2000, 300),
    3: (3, 5, 2000, 300),
    4: (3, 5, 2000, 300),
    5: (3, 5, 2000, 300),
    6: (3, 4, 2000, 300),
    7: (16, 0, 0, 0),
}
# rx200.md §1.2: ID → Return_Delay_Time, Velocity_Limit, Min/Max_Position_Limit, Secondary_ID.
EXPECTED_EEPROM = {
    1: (0, 131, 0, 4095, 255),
    2: (0, 131, 819, 3333, 255),
    3: (0, 131, 819, 3333, 2),
    4: (0, 131, 819, 3106, 255),
    5: (0, 131, 910, 3447, 255),
    6: (0, 131, 0, 4095, 255),
    7: (0, 131, 0, 4095, 255),
}
EEPROM_REGISTERS = ("Return_Delay_Time", "Velocity_Limit", "Min_Position_Limit", "Max_Position_Limit", "Secondary_ID")
COMMAND_REGISTERS = ("Goal_Position", "Profile_Velocity", "Profile_Acceleration", "Goal_PWM")


def registers(arm, names, ids=ALL_IDS):
    return {sid: tuple(arm.bus.read(sid, name, ignore_alert=True) for name in names) for sid in ids}


def true_angles(chain):
    return np.array([chain.servo(sid).joint_angle() for sid in ARM_IDS])


def move_and_time(arm, clock, goal, moving_time, accel_time=0.3, tolerance=0.002):
    """Command a move; the virtual time from the goals going out (``set_positions`` returning) until a joint
    state first shows every joint within ``tolerance``."""
    arm.set_positions(goal, moving_time, accel_time)
    start = clock.now()
    while True:
        state = arm.next_state()
        if np.max(np.abs(state.positions - goal)) < tolerance:
            return state.timestamp - start
        assert state.timestamp - start < 2 * moving_time, f"no arrival: {state.positions} vs {goal}"


def test_start_up_leaves_the_register_state_of_the_reference_and_does_not_move(chain, clock):
    before = np.array([chain.servo(sid).joint_angle() for sid in ALL_IDS])
    with RX200Driver(chain.port_name, clock, latency_ms=LATENCY_MS) as arm:
        assert registers(arm, RUNTIME_REGISTERS) == EXPECTED_RUNTIME
        assert registers(arm, EEPROM_REGISTERS) == EXPECTED_EEPROM
        assert registers(arm, ("Torque_Enable",)) == {sid: (1,) for sid in ALL_IDS}
        assert arm.bus.read(7, "Goal_PWM") == 0
        # Shadow calibration, reverse mode: HO = s − m; the shadow then reads what the shoulder reads.
        assert arm.bus.read(3, "Homing_Offset") == -6
        assert abs(arm.bus.read(3, "Present_Position") - arm.bus.read(2, "Present_Position")) <= 1
        assert {sid: info.model for sid, info in arm.servos.items()} == {
            1: 1060,
            2: 1020,
            3: 1020,
            4: 1020,
            5: 1060,
            6: 1060,
            7: 1060,
        }
        state = arm.next_state()
        np.testing.assert_allclose(state.positions, SLEEP, atol=0.003)
        assert state.effort_units == ("%", "mA", "mA", "%", "%") and state.gripper_effort_unit == "%"
        clock.sleep(0.5)
        after = np.array([chain.servo(sid).joint_angle() for sid in ALL_IDS])
        # Nothing moved: the chain was built resting in the sleep pose, and the shadow (ID 3) was re-zeroed
        # onto the shoulder by its homing offset.
        np.testing.assert_allclose(after[[0, 1, 3, 4, 5]], SLEEP, atol=0.003)
        assert after[6] == pytest.approx(before[6], abs=0.003)
        assert after[2] == pytest.approx(after[1], abs=0.003)


def test_state_thread_publishes_at_100_hz_with_health(arm, clock):
    first = arm.next_state()
    clock.sleep(1.0)
    last = arm.state
    rate = (last.seq - first.seq) / (last.timestamp - first.timestamp)
    assert rate >= 95.0
    assert last.positions.flags.writeable is False
    health = last.health_of(4)
    assert health.joint == "elbow" and health.hardware_error == 0
    assert 20 < health.temperature_c < 80 and 10 < health.voltage_v < 14


def test_move_reaches_its_goal_in_the_moving_time_and_the_shadow_follows(arm, chain, clock):
    goal = np.array([0.6, -0.9, 0.8, 0.3, -0.5])
    elapsed = move_and_time(arm, clock, goal, moving_time=2.0)
    assert 0.95 * 2.0 <= elapsed <= 1.05 * 2.0
    np.testing.assert_allclose(true_angles(chain), goal, atol=0.003)
    assert chain.servo(3).joint_angle() == pytest.approx(chain.servo(2).joint_angle(), abs=0.003)
    elapsed = move_and_time(arm, clock, np.array([0.0, -0.5, 0.5, 0.0, 0.0]), moving_time=2.5, accel_time=0.5)
    assert 0.95 * 2.5 <= elapsed <= 1.05 * 2.5
    assert registers(arm, ("Profile_Velocity", "Profile_Acceleration"), (1, 2, 3)) == {
        sid: (2500, 500) for sid in (1, 2, 3)
    }


def test_profile_registers_are_written_only_when_the_times_change(arm, clock):
    goal = np.array([0.2, -1.6, 1.4, 0.7, 0.0])
    arm.set_positions(goal, 2.0, 0.3)
    arm.bus.write(6, "Profile_Acceleration", 301)  # a marker the driver would overwrite
    arm.set_positions(goal, 2.0, 0.3)
    assert arm.bus.read(6, "Profile_Acceleration") == 301
    arm.set_positions(goal, 2.5, 0.3)
    assert arm.bus.read(6, "Profile_Acceleration") == 300


@pytest.mark.parametrize(
    ("goal", "moving_time", "message"),
    [
        ([0.0, -1.8, 1.55, 2.5, 0.0], 2.0, r"wrist_angle target 2\.500 rad is outside its limits"),
        ([0.0, 2.5, 1.55, 0.8, 0.0], 5.0, r"shoulder target 2\.500 rad is outside its limits"),
        (
            [0.0, 0.0, 0.5, 0.8, 0.0],
            1.0,
            r"shoulder would move 1\.\d+ rad in 1\.00 s = 1\.80 rad/s, above its "
            r"1\.00 rad/s limit; use a moving time of at least 1\.80 s",
        ),
        ([3.0, -1.8, 1.55, 0.8, 0.0], 0.6, r"waist would move 3\.000 rad in 0\.60 s"),
        ([0.0, -1.8, float("nan"), 0.8, 0.0], 2.0, "5 finite angles"),
    ],
)
def test_bad_commands_are_refused_without_writing_anything(arm, goal, moving_time, message):
    arm.next_state()
    before = registers(arm, COMMAND_REGISTERS, ARM_IDS)
    with pytest.raises(UnreachableError, match=message):
        arm.set_positions(goal, moving_time, 0.3)
    assert registers(arm, COMMAND_REGISTERS, ARM_IDS) == before


def test_estop_mid_move_stops_every_servo_within_50_ms(arm, chain, clock, wait_for):
    arm.set_positions([0.8, -0.8, 0.8, 0.0, 0.8], 2.0, 0.3)
    clock.sleep(1.0)
    assert abs(arm.state.velocities[0]) > 0.3  # in flight
    started = clock.now()
    arm.estop()
    assert wait_for(lambda: not any(chain.servo(sid).read(64, 1)[1][0] for sid in ALL_IDS), 0.050, step=0.0005)
    took = clock.now() - started
    assert took < 0.050, f"e-stop took {took * 1000:.1f} ms"
    stopped = true_angles(chain)
    clock.sleep(0.5)
    np.testing.assert_allclose(true_angles(chain), stopped, atol=1e-9)
    assert "e-stopped" in arm.status
    with pytest.raises(HardwareError, match="e-stopped"):
        arm.set_positions(stopped, 2.0, 0.3)
    arm.torque_on()
    clock.sleep(0.3)
    np.testing.assert_allclose(true_angles(chain), stopped, atol=0.003)  # torque on where it stopped
    assert move_and_time(arm, clock, np.array([0.0, -0.8, 0.8, 0.0, 0.0]), 2.0) == pytest.approx(2.0, rel=0.05)


def test_estop_overtakes_a_busy_bus(arm, chain, clock):
    """Worst case: two more threads hammer the bus with reads while the e-stop comes in (simulated time; the
    real-time figure is in benchmarks/bus.py)."""
    stop = threading.Event()
    reads = []

    def hammer():
        while not stop.is_set():
            arm.bus.sync_read(ALL_IDS, *JOINT_STATE_REGISTERS, spare_bytes=JOINT_STATE_SPARE_BYTES)
            reads.append(clock.now())

    threads = [clock.thread(hammer, f"hammer-{i}") for i in range(2)]
    for thread in threads:
        thread.start()
    clock.sleep(0.05)
    started = clock.now()
    arm.estop()
    took = clock.now() - started
    stop.set()
    for thread in threads:
        thread.join()
    assert len(reads) > 20, "the bus was busy"
    assert all(chain.servo(sid).read(64, 1)[1][0] == 0 for sid in ALL_IDS)
    assert took < 0.050, f"e-stop took {took * 1000:.1f} ms"


def test_torque_off_lets_the_arm_be_moved_by_hand(arm, chain, clock):
    arm.torque_off()
    chain.servo(1).move_by_hand(0.4)
    chain.servo(4).move_by_hand(1.2)
    clock.sleep(0.1)
    state = arm.next_state()
    assert state.positions[0] == pytest.approx(0.4, abs=0.003)
    assert state.positions[2] == pytest.approx(1.2, abs=0.003)
    arm.torque_on()
    clock.sleep(0.3)
    assert chain.servo(1).joint_angle() == pytest.approx(0.4, abs=0.003)  # no snap back to the old goal


def test_hardware_error_names_the_joint_refuses_moves_until_reboot_restores_ram(arm, chain, clock, wait_for):
    goal = np.array([0.0, -1.6, 1.4, 0.6, 0.0])
    arm.set_positions(goal, 1.5, 0.4)
    clock.sleep(1.6)
    chain.servo(4).inject_hardware_error(0x20)
    assert wait_for(lambda: arm.hardware_errors, timeout=1.5) == {4: 0x20}
    assert "servo 4 (elbow)" in arm.status and "overload" in arm.status
    assert arm.next_state().health_of(4).error_names == ["overload"]
    before = registers(arm, COMMAND_REGISTERS, ARM_IDS)
    with pytest.raises(ServoError, match=r"servo 4 \(elbow\): command refused: hardware error — overload") as err:
        arm.set_positions(SLEEP, 2.0, 0.3)
    assert (err.value.servo_id, err.value.hardware_error) == (4, 0x20)
    assert registers(arm, COMMAND_REGISTERS, ARM_IDS) == before
    assert arm.reboot_servos() == [4]
    assert arm.hardware_errors == {}
    assert registers(arm, ("Profile_Velocity", "Profile_Acceleration", "Torque_Enable")) == {
        **{sid: (1500, 400, 1) for sid in (1, 2, 3, 4, 5, 6)},
        7: (0, 0, 1),
    }
    assert arm.bus.read(7, "Goal_PWM") == 0 and arm.bus.read(4, "Operating_Mode") == 3
    clock.sleep(0.6)  # a health poll after the reboot must not bring the error back
    assert arm.hardware_errors == {}
    elapsed = move_and_time(arm, clock, np.array([0.5, -0.9, 0.5, 0.0, 0.0]), 2.0, 0.4)
    assert elapsed == pytest.approx(2.0, rel=0.05)


def test_rebooting_the_shoulder_reboots_its_shadow_too(arm, chain):
    chain.servo(3).inject_hardware_error(0x04)
    assert arm.reboot_servos() == [2, 3]
    assert registers(arm, ("Torque_Enable", "Profile_Velocity"), (2, 3)) == {2: (1, 2000), 3: (1, 2000)}


def test_unplugged_port_is_reported_and_reconnect_resumes(arm, chain, clock, wait_for):
    arm.next_state()
    chain.unplug()
    assert wait_for(lambda: arm.bus.lost, timeout=1.0)
    assert "lost — the simulated chain's port was closed" in arm.status
    stale = arm.state
    clock.sleep(0.2)
    assert arm.state is stale  # nothing fresh-looking while the port is gone
    with pytest.raises(PortLostError):
        arm.set_positions(SLEEP, 2.0, 0.3)
    chain.replug()
    arm.reconnect()
    assert arm.status == "ok"
    assert arm.next_state().seq > stale.seq
    assert move_and_time(arm, clock, np.array([0.8, -1.2, 1.0, 0.4, 0.5]), 2.0) == pytest.approx(2.0, rel=0.05)


def test_gripper_stalls_on_a_block_and_reports_its_opening(arm, chain, clock, wait_for):
    arm.next_state()
    chain.servo(7).set_stall_limit(angle_from_opening(42.0))
    arm.gripper_close(pressure=0.5)
    assert arm.bus.read(7, "Goal_PWM") == -250
    assert wait_for(lambda: arm.gripper_status == "holding", timeout=3.0)
    assert arm.gripper_opening_mm == pytest.approx(42.0, abs=0.5)
    assert arm.grasp_confirmed(38.0, 46.0) and not arm.grasp_confirmed(30.0, 35.0)
    assert arm.bus.read(7, "Goal_PWM") == 0
    chain.servo(7).set_stall_limit(None)
    arm.gripper_open(pressure=1.0)
    assert arm.bus.read(7, "Goal_PWM") == 350
    assert wait_for(lambda: arm.gripper_status == "open", timeout=3.0)
    assert arm.gripper_opening_mm >= MAX_OPENING - 0.5 and arm.bus.read(7, "Goal_PWM") == 0
    arm.gripper_close()
    assert wait_for(lambda: arm.gripper_status == "closed", timeout=3.0)
    assert arm.gripper_opening_mm <= MIN_OPENING + 0.5 and not arm.grasp_confirmed(MIN_OPENING, MAX_OPENING)


def test_faulty_bus_never_reports_a_wrong_position_and_keeps_95_percent_of_updates(clock):
    """60 s of virtual time with 5 % of replies dropped or corrupted while the arm moves back and forth.

    Timeouts are sized for a 2 ms adapter latency here, so that lost replies cost little time. The data of a
    state was read after the previous state was published and before its own timestamp, so its angles must lie
    within what the chain truly showed in that interval. At least 95 % of the read cycles must deliver a state
    (the absolute rate under faults depends on the machine: see benchmarks/bus.py --faults).
    """
    with rx200_chain(clock) as chain, RX200Driver(chain.port_name, clock, latency_ms=2.0) as arm:
        truth: list[tuple[float, float, np.ndarray]] = []  # (clock before, clock after, true angles)
        states: dict[int, object] = {}
        done = threading.Event()

        def sample():
            while not done.is_set():
                before = clock.now()
                angles = true_angles(chain)
                truth.append((before, clock.now(), angles))
                state = arm.state
                states[state.seq] = state
                clock.sleep(0.002)

        sampler = clock.thread(sample, "sampler")
        arm.next_state()
        chain.set_reply_faults(drop=0.025, corrupt=0.025, seed=7)
        first = arm.stats()
        sampler.start()
        goals = [np.array([0.8, -1.2, 1.0, 0.4, 0.6]), np.array([-0.8, -1.6, 1.4, 0.8, -0.6])]
        for i in range(30):
            arm.set_positions(goals[i % 2], 1.8, 0.3)
            clock.sleep(2.0)
        done.set()
        sampler.join()
        last = arm.stats()

    cycles, updates = last.cycles - first.cycles, last.updates - first.updates
    assert last.failures > first.failures  # the faults did hit the state reads
    assert updates >= 0.95 * cycles, f"only {updates} of {cycles} read cycles delivered a state"
    after = np.array([t for _, t, _ in truth])
    before = np.array([t for t, _, _ in truth])
    angles = np.array([a for _, _, a in truth])
    checked = 0
    for seq, state in states.items():
        previous = states.get(seq - 1)
        if previous is None or previous.timestamp < after[0] or state.timestamp > before[-1]:
            continue
        # Truth samples bracketing [previous.timestamp, state.timestamp]; within one move each joint is monotonic.
        first_index = max(int(np.searchsorted(after, previous.timestamp)) - 1, 0)
        last_index = int(np.searchsorted(before, state.timestamp, side="right")) + 1
        window = angles[first_index:last_index]
        low, high = window.min(axis=0) - 0.004, window.max(axis=0) + 0.004
        assert np.all((low <= state.positions) & (state.positions <= high)), (seq, state.positions, low, high)
        checked += 1
    assert checked > 1000


def test_a_servo_that_stops_answering_is_named_and_no_state_is_made_up(arm, chain, clock, wait_for):
    arm.next_state()
    chain.servo(5).set_responsive(False)
    # Each failed read cycle costs 3 attempts × (35 ms timeout + 35 ms of quiet line): seconds of virtual time.
    assert wait_for(lambda: "servo 5 (wrist_angle) not answering" in arm.status, timeout=10.0)
    stale, failures = arm.state, arm.stats().failures
    clock.sleep(2.0)
    assert arm.state is stale and arm.stats().failures > failures
    chain.servo(5).set_responsive(True)
    assert wait_for(lambda: arm.status == "ok" and arm.state is not stale, timeout=5.0)
