"""The servo bus through the real dynamixel-sdk against the virtual chain: ping, registers, sync I/O, failures."""

import dynamixel_sdk as sdk
import pytest
from conftest import LATENCY_MS

from armlab.hardware.arm import JOINT_STATE_REGISTERS, JOINT_STATE_SPARE_BYTES, SERVO_NAMES
from armlab.hardware.control_table import XL430_W250, XM430_W350, register_span
from armlab.hardware.dynamixel import DynamixelBus, PortLostError, ServoError
from armlab.hardware.sim.servos import RX200_MODELS, rx200_chain
from armlab.sim_clock import SimClock


@pytest.fixture
def bus(chain, clock):
    with DynamixelBus(chain.port_name, names=SERVO_NAMES, latency_ms=LATENCY_MS, clock=clock) as open_bus:
        yield open_bus


def joint_state(bus, ids):
    """The driver's joint-state Sync Read of ``ids``."""
    return bus.sync_read(ids, *JOINT_STATE_REGISTERS, spare_bytes=JOINT_STATE_SPARE_BYTES)


def test_missing_port_names_the_port_and_what_to_do(tmp_path):
    missing = str(tmp_path / "ttyDXL")
    with pytest.raises(ServoError, match=r"cannot open serial port .*ttyDXL.*U2D2 is plugged in"):
        DynamixelBus(missing).open()


def test_ping_reads_model_and_firmware_of_every_servo(bus):
    for servo_id, model in RX200_MODELS.items():
        info = bus.ping(servo_id)
        assert (info.model, info.model_name) == (model, {XM430_W350: "XM430-W350", XL430_W250: "XL430-W250"}[model])
        assert info.firmware == 45
    assert [info.servo_id for info in bus.scan()] == list(range(1, 8))


def test_model_is_read_by_ping_never_assumed(clock):
    with rx200_chain(clock, models={5: XM430_W350}) as chain, DynamixelBus(chain.port_name, clock=clock) as bus:
        assert bus.ping(5).model == XM430_W350
        assert "Present_Current" in joint_state(bus, [5])[5]


def test_named_registers_round_trip_with_sign(bus):
    bus.write(3, "Homing_Offset", -6)
    assert bus.read(3, "Homing_Offset") == -6
    bus.write(7, "Goal_PWM", -250)
    assert bus.read(7, "Goal_PWM") == -250
    assert bus.read(2, "Velocity_Limit") == 200  # XM430 factory default
    assert bus.read(1, "Velocity_Limit") == 265  # XL430 factory default


def test_status_errors_are_decoded_with_servo_and_joint(bus):
    bus.write(4, "Torque_Enable", 1)
    with pytest.raises(ServoError, match=r"servo 4 \(elbow\): write Drive_Mode = 1 refused — access error") as err:
        bus.write(4, "Drive_Mode", 1)
    assert err.value.status_error == 7 and err.value.servo_id == 4 and err.value.joint == "elbow"
    bus.write(4, "Torque_Enable", 0)
    bus.write(4, "Max_Position_Limit", 3000)
    with pytest.raises(ServoError, match=r"servo 4 \(elbow\).*limit") as err:
        bus.write(4, "Goal_Position", 3500)
    assert err.value.status_error in (4, 6)
    with pytest.raises(ServoError, match="has no register Present_Current"):
        bus.read(1, "Present_Current")  # an XL430 has Present_Load at 126


def test_alert_bit_reads_and_names_the_hardware_error(bus, chain):
    chain.servo(4).inject_hardware_error(0x20)
    with pytest.raises(ServoError, match=r"servo 4 \(elbow\).*hardware error — overload") as err:
        bus.read(4, "Present_Position")
    assert err.value.hardware_error == 0x20
    assert bus.read(4, "Present_Position", ignore_alert=True) > 0
    bus.reboot(4)
    assert bus.read(4, "Hardware_Error_Status") == 0


def test_sync_read_decodes_each_model_and_never_returns_partial_data(bus, chain):
    data = joint_state(bus, [1, 2, 4, 5, 6, 7])
    assert set(data[2]) == {"Present_Current", "Present_Velocity", "Present_Position"}
    assert set(data[1]) == {"Present_Load", "Present_Velocity", "Present_Position"}
    assert data[4]["Present_Position"] == bus.read(4, "Present_Position")
    chain.servo(5).set_responsive(False)
    with pytest.raises(ServoError, match=r"servos \[1, 2, 4, 5, 6, 7\].*COMM_RX_TIMEOUT") as err:
        joint_state(bus, [1, 2, 4, 5, 6, 7])
    assert err.value.comm_result == sdk.COMM_RX_TIMEOUT
    with pytest.raises(ServoError, match=r"servo 5 \(wrist_angle\): read Present_Position failed after 3 attempts"):
        bus.read(5, "Present_Position")
    chain.servo(5).set_responsive(True)
    assert joint_state(bus, [1, 2, 4, 5, 6, 7])[5]["Present_Position"] == bus.read(5, "Present_Position")


def test_sync_read_names_one_run_of_bytes_on_every_model():
    assert register_span("Present_Current", "Present_Position") == (126, 10)  # Present_Load on an XL430
    assert register_span("Present_Position", "Present_Position") == (132, 4)
    with pytest.raises(ValueError, match="no known model has a register Present_Torque"):
        register_span("Present_Torque", "Present_Position")
    with pytest.raises(ValueError, match="ends before"):
        register_span("Present_Position", "Present_Velocity")


def test_sync_write_goal_pwm_and_positions(bus):
    bus.sync_write("Goal_PWM", {7: 120, 6: -80})
    assert (bus.read(7, "Goal_PWM"), bus.read(6, "Goal_PWM")) == (120, -80)
    bus.sync_write("Goal_Position", {1: 2100, 6: 1990})
    assert (bus.read(1, "Goal_Position"), bus.read(6, "Goal_Position")) == (2100, 1990)


def test_faulty_replies_are_retried_and_never_decoded_wrong(chain, clock):
    bus = DynamixelBus(chain.port_name, latency_ms=2.0, clock=clock).open()  # short timeouts: lost replies cost little
    truth = bus.sync_read(range(1, 8), "Velocity_Limit", "Min_Position_Limit")  # constant
    chain.set_reply_faults(drop=0.05, corrupt=0.05, seed=3)
    good = 0
    for _ in range(150):
        try:
            assert bus.sync_read(range(1, 8), "Velocity_Limit", "Min_Position_Limit") == truth
            good += 1
        except ServoError as exc:
            assert exc.comm_result in (sdk.COMM_RX_TIMEOUT, sdk.COMM_RX_CORRUPT)
        assert bus.read(4, "Min_Position_Limit", retries=6) == truth[4]["Min_Position_Limit"]
    assert good >= 100  # 3 attempts per sync read of 7 replies: 86 % expected
    bus.close()


def test_lost_port_is_reported_and_reconnect_reopens_it(bus, chain):
    chain.unplug()
    with pytest.raises(PortLostError, match=r"serial port .*ttyDXL lost — the simulated chain's port was closed"):
        bus.read(1, "Present_Position")
    assert bus.lost
    with pytest.raises(PortLostError):
        joint_state(bus, [1, 2])
    with pytest.raises(ServoError, match="cannot open serial port"):
        bus.reconnect()
    chain.replug()
    bus.reconnect()
    assert not bus.lost
    assert bus.ping(2).model == XM430_W350


class HardwareLikeClock(SimClock):
    """Simulated time that says it is real time, as the clock of a bus on a U2D2 does: the bus words its
    messages for real cables, while the timeouts still run in simulated time (no outcome depends on load)."""

    simulated = False


@pytest.fixture
def hardware_like_clock():
    clock = HardwareLikeClock()
    yield clock
    clock.close()


def test_on_real_hardware_the_messages_say_what_to_check(hardware_like_clock):
    """The same faults on a real-time bus name the cables to check; in simulation (below) they say it is the
    simulation."""
    clock = hardware_like_clock
    with rx200_chain(clock) as chain, DynamixelBus(chain.port_name, names=SERVO_NAMES, clock=clock) as bus:
        chain.servo(5).set_responsive(False)
        with pytest.raises(ServoError, match=r"servo 5 \(wrist_angle\): ping failed .*check the servo's power and "
                                             r"daisy-chain cable"):
            bus.ping(5)
        chain.unplug()
        with pytest.raises(PortLostError, match=r"lost — check the U2D2 USB cable"):
            bus.read(1, "Present_Position")


def test_in_simulation_a_servo_that_does_not_answer_is_said_to_be_simulated(bus, chain):
    chain.servo(5).set_responsive(False)
    with pytest.raises(ServoError, match=r"in simulation: the simulated servo did not answer .*no cable to check"):
        bus.ping(5)
