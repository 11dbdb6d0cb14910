"""The virtual servo chain, driven through the real dynamixel_sdk over a real pty (no mocks).

The chain and the test run in simulated time (``SimClock``): a 2 s move takes no longer than the computer needs,
and the SDK's port waits for replies through the clock (``ClockedPortHandler``), so a busy machine changes
nothing.
"""

from __future__ import annotations

import math
import os
import select
import termios
import tty

import pytest
import serial
from dynamixel_sdk import (
    COMM_RX_CORRUPT,
    COMM_RX_TIMEOUT,
    COMM_SUCCESS,
    GroupBulkRead,
    GroupBulkWrite,
    GroupSyncRead,
    GroupSyncWrite,
    PacketHandler,
    PortHandler,
)

from armlab.errors import ArmLabError
from armlab.hardware.control_table import ALERT_BIT, XL430_W250, XM430_W350, to_signed
from armlab.hardware.dynamixel import SDK_LATENCY_MS, ClockedPortHandler
from armlab.hardware.sim import profile
from armlab.hardware.sim.protocol2 import PacketParser, build_packet, build_status, crc16, stuff, unstuff
from armlab.hardware.sim.servos import SHADOW_MECHANICAL_OFFSET, rx200_chain
from armlab.kinematics.gripper import CLOSED_ANGLE, OPEN_ANGLE, opening_from_angle
from armlab.sim_clock import SimClock

ACCESS, DATA_RANGE, DATA_LENGTH, DATA_LIMIT = 0x07, 0x04, 0x05, 0x06

# e-manual Protocol 2.0 examples (rx200.md §3.1): packet without CRC, CRC low/high.
VECTORS = {
    "ping": ("FF FF FD 00 01 03 00 01", "19 4E"),
    "ping_status": ("FF FF FD 00 01 07 00 55 00 06 04 26", "65 5D"),
    "broadcast_ping": ("FF FF FD 00 FE 03 00 01", "31 42"),
    "read": ("FF FF FD 00 01 07 00 02 84 00 04 00", "1D 15"),
    "read_status": ("FF FF FD 00 01 08 00 55 00 A6 00 00 00", "8C C0"),
    "write": ("FF FF FD 00 01 09 00 03 74 00 00 02 00 00", "CA 89"),
    "empty_status": ("FF FF FD 00 01 04 00 55 00", "A1 0C"),
    "reboot": ("FF FF FD 00 01 03 00 08", "2F 4E"),
    "sync_read": ("FF FF FD 00 FE 09 00 82 84 00 04 00 01 02", "CE FA"),
    "sync_write": ("FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00", "82 87"),
    "bulk_read": ("FF FF FD 00 FE 0D 00 92 01 90 00 02 00 02 92 00 01 00", "1A 05"),
}


def vector(name: str) -> bytes:
    body, crc = VECTORS[name]
    return bytes.fromhex(body + crc)


# ----- framing ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(VECTORS))
def test_crc_matches_every_emanual_vector(name):
    body, crc = (bytes.fromhex(part) for part in VECTORS[name])
    value = crc16(body)
    assert bytes([value & 0xFF, value >> 8]) == crc


@pytest.mark.parametrize("name", sorted(VECTORS))
def test_packet_builder_reproduces_every_emanual_vector(name):
    packet = vector(name)
    dxl_id, instruction, params = packet[4], packet[7], packet[8:-2]
    assert build_packet(dxl_id, instruction, params) == packet
    if instruction == 0x55:
        assert build_status(dxl_id, params[0], params[1:]) == packet


def test_stuffing_and_parser_survive_noise_split_input_and_bad_crc():
    params = bytes([0x74, 0x00, 0xFF, 0xFF, 0xFD, 0x00])
    packet = build_packet(1, 0x03, params)
    assert b"\xff\xff\xfd\xfd" in packet and unstuff(stuff(params)) == params
    parser = PacketParser()
    stream = b"\x00\xff\x12" + packet + packet[:5]
    got = parser.feed(stream[:9]) + parser.feed(stream[9:])
    assert [(p.dxl_id, p.instruction, p.params, p.crc_ok) for p in got] == [(1, 0x03, params, True)]
    assert parser.pending
    bad = bytearray(packet)
    bad[-1] ^= 0x01
    got = parser.feed(packet[5:]) + parser.feed(bytes(bad))
    assert [p.crc_ok for p in got] == [True, False]


def capture(send) -> bytes:
    """Bytes the real SDK writes to a bare pty when ``send(port, packet_handler)`` runs (nobody answers)."""
    master, slave = os.openpty()
    tty.setraw(master)
    tty.setraw(slave)
    port = PortHandler(os.ttyname(slave))
    try:
        assert port.openPort()
        send(port, PacketHandler(2.0))
        data = b""
        while select.select([master], [], [], 0.05)[0]:
            data += os.read(master, 4096)
        return data
    finally:
        port.closePort()
        os.close(master)
        os.close(slave)


def _sync_read(port, ph):
    group = GroupSyncRead(port, ph, 132, 4)
    group.addParam(1)
    group.addParam(2)
    group.txPacket()


def _sync_write(port, ph):
    group = GroupSyncWrite(port, ph, 116, 4)
    group.addParam(1, (150).to_bytes(4, "little"))
    group.addParam(2, (170).to_bytes(4, "little"))
    group.txPacket()


def _bulk_read(port, ph):
    group = GroupBulkRead(port, ph)
    group.addParam(1, 144, 2)
    group.addParam(2, 146, 1)
    group.txPacket()


SDK_SENDS = {
    "ping": lambda port, ph: ph.ping(port, 1),
    "read": lambda port, ph: ph.read4ByteTxRx(port, 1, 132),
    "write": lambda port, ph: ph.write4ByteTxRx(port, 1, 116, 512),
    "reboot": lambda port, ph: ph.reboot(port, 1),
    "sync_read": _sync_read,
    "sync_write": _sync_write,
    "bulk_read": _bulk_read,
}


@pytest.mark.parametrize("name", sorted(SDK_SENDS))
def test_sdk_sends_exactly_the_emanual_bytes(name):
    assert capture(SDK_SENDS[name]) == vector(name)


# ----- the chain through the SDK ----------------------------------------------------------------------------


@pytest.fixture
def clock():
    clock = SimClock()
    yield clock
    clock.close()


@pytest.fixture
def chain(clock):
    with rx200_chain(clock) as chain:
        yield chain


def clocked_port(path, clock) -> ClockedPortHandler:
    """The SDK's port, waiting and timing replies on ``clock``, sized for the SDK's default latency."""
    return ClockedPortHandler(path, SDK_LATENCY_MS, clock)


@pytest.fixture
def bus(chain, clock):
    port = clocked_port(chain.port_name, clock)
    assert port.openPort()
    yield port, PacketHandler(2.0)
    if port.is_open:
        port.closePort()


def ok(result):
    """Unpack an SDK (value…, comm result, error) tuple, asserting success."""
    *value, comm, error = result if isinstance(result, tuple) else (result,)
    assert comm == COMM_SUCCESS and error == 0, (comm, error)
    return value[0] if value else None


def read(bus, dxl_id, address, size):
    port, ph = bus
    fn = {1: ph.read1ByteTxRx, 2: ph.read2ByteTxRx, 4: ph.read4ByteTxRx}[size]
    return to_signed(ok(fn(port, dxl_id, address)), size)


def write(bus, dxl_id, address, size, value):
    """Write and return the status error byte (the communication itself must succeed)."""
    port, ph = bus
    fn = {1: ph.write1ByteTxRx, 2: ph.write2ByteTxRx, 4: ph.write4ByteTxRx}[size]
    comm, error = fn(port, dxl_id, address, value & ((1 << (8 * size)) - 1))
    assert comm == COMM_SUCCESS, ph.getTxRxResult(comm)
    return error


def setup_interbotix(bus):
    """What the station driver does at start-up: Interbotix EEPROM values, shadow calibration, arm modes."""
    for dxl_id in (1, 2, 3, 4, 5, 6, 7):
        assert write(bus, dxl_id, 64, 1, 0) == 0
    for dxl_id, drive, low, high, secondary in [(1, 0, 0, 4095, 255), (2, 0, 819, 3333, 255),
                                                (3, 1, 819, 3333, 2), (4, 1, 819, 3106, 255),
                                                (5, 1, 910, 3447, 255), (6, 0, 0, 4095, 255),
                                                (7, 0, 0, 4095, 255)]:
        for address, size, value in [(9, 1, 0), (10, 1, drive), (44, 4, 131), (52, 4, low), (48, 4, high),
                                     (12, 1, secondary)]:
            assert write(bus, dxl_id, address, size, value) == 0
    master = read(bus, 2, 132, 4)
    assert write(bus, 3, 20, 4, 0) == 0
    shadow = read(bus, 3, 132, 4)
    assert write(bus, 3, 20, 4, shadow - master) == 0
    for dxl_id in (1, 2, 3, 4, 5, 6):
        drive = read(bus, dxl_id, 10, 1)
        assert write(bus, dxl_id, 10, 1, drive | 0x04) == 0
        assert write(bus, dxl_id, 11, 1, 3) == 0
        assert write(bus, dxl_id, 112, 4, 2000) == 0
        assert write(bus, dxl_id, 108, 4, 300) == 0
    assert write(bus, 7, 11, 1, 16) == 0
    for dxl_id in (1, 2, 4, 5, 6, 7):
        assert write(bus, dxl_id, 64, 1, 1) == 0


def test_ping_returns_each_model_number_and_broadcast_ping_lists_all(bus):
    port, ph = bus
    expected = {1: XL430_W250, 2: XM430_W350, 3: XM430_W350, 4: XM430_W350, 5: XL430_W250, 6: XL430_W250,
                7: XL430_W250}
    assert {i: ok(ph.ping(port, i)) for i in expected} == expected
    found, comm = ph.broadcastPing(port)
    assert comm == COMM_SUCCESS
    assert {i: model for i, (model, _firmware) in found.items()} == expected
    assert ph.ping(port, 9)[1] == COMM_RX_TIMEOUT


def test_model_override_and_factory_sleep_pose(clock):
    with rx200_chain(clock, models={5: XM430_W350}) as chain:
        port = clocked_port(chain.port_name, clock)
        assert port.openPort()
        bus = (port, PacketHandler(2.0))
        assert ok(bus[1].ping(port, 5)) == XM430_W350
        assert read(bus, 4, 10, 1) == 1  # reversed as the Interbotix configuration leaves it in EEPROM
        assert read(bus, 1, 10, 1) == 0
        counts = [read(bus, i, 132, 4) for i in (1, 2, 4, 5, 6)]
        port.closePort()
    assert counts == [2048, 875, 3058, 2570, 2048]


def test_read_write_and_the_firmware_write_checks(bus):
    assert write(bus, 1, 65, 1, 1) == 0 and read(bus, 1, 65, 1) == 1
    assert write(bus, 1, 84, 2, 1234) == 0 and read(bus, 1, 84, 2) == 1234
    assert write(bus, 1, 100, 2, -300) == 0 and read(bus, 1, 100, 2) == -300
    assert write(bus, 1, 132, 4, 100) == ACCESS  # read-only
    assert write(bus, 1, 70, 1, 1) == ACCESS
    assert write(bus, 1, 116, 2, 100) == DATA_LENGTH  # half of a 4-byte register
    assert write(bus, 1, 11, 1, 0) == DATA_RANGE  # current mode: the XL430 has none
    assert write(bus, 2, 11, 1, 0) == 0  # ... the XM430 has
    assert write(bus, 1, 100, 2, 886) == DATA_LIMIT  # beyond PWM Limit
    assert write(bus, 2, 52, 4, 819) == 0 and write(bus, 2, 48, 4, 3333) == 0
    assert write(bus, 2, 11, 1, 3) == 0
    assert write(bus, 2, 116, 4, 500) == DATA_LIMIT  # below Min Position Limit
    assert read(bus, 1, 144, 2) == 120 and 20 <= read(bus, 1, 146, 1) <= 40


def test_eeprom_is_locked_while_torque_is_on(bus):
    assert write(bus, 1, 64, 1, 1) == 0
    assert write(bus, 1, 10, 1, 4) == ACCESS
    assert write(bus, 1, 48, 4, 3000) == ACCESS
    assert read(bus, 1, 10, 1) == 0
    assert write(bus, 1, 65, 1, 1) == 0  # RAM still writable
    assert write(bus, 1, 64, 1, 0) == 0
    assert write(bus, 1, 10, 1, 4) == 0 and read(bus, 1, 10, 1) == 4


def replies_to(bus, send, clock) -> list:
    """Every status packet that arrives within 50 ms after ``send(port, ph)``."""
    port, ph = bus
    send(port, ph)
    clock.sleep(0.05)
    return PacketParser().feed(port.readPort(4096))


def test_shadow_follows_its_secondary_id_and_never_replies(chain, bus, clock):
    port, ph = bus
    setup_interbotix(bus)
    assert read(bus, 3, 132, 4) == read(bus, 2, 132, 4)  # calibrated
    assert read(bus, 3, 20, 4) == -SHADOW_MECHANICAL_OFFSET
    assert read(bus, 3, 64, 1) == 1  # torque on through ID 2
    got = replies_to(bus, lambda p, h: h.write4ByteTxOnly(p, 2, 116, 2048), clock)
    assert [(s.dxl_id, s.instruction) for s in got] == [(2, 0x55)]
    read_2 = build_packet(2, 0x02, bytes([132, 0, 4, 0]))
    assert [s.dxl_id for s in replies_to(bus, lambda p, h: p.writePort(read_2), clock)] == [2]
    assert [s.dxl_id for s in replies_to(bus, lambda p, h: p.writePort(build_packet(2, 0x01)), clock)] == [2]
    group = GroupSyncWrite(port, ph, 116, 4)
    group.addParam(2, (1500).to_bytes(4, "little"))
    assert group.txPacket() == COMM_SUCCESS
    clock.sleep(2.2)
    assert read(bus, 2, 132, 4) == 1500 and read(bus, 3, 132, 4) == 1500
    assert chain.servo(3).joint_angle() == pytest.approx(chain.servo(2).joint_angle())
    assert write(bus, 2, 64, 1, 0) == 0 and read(bus, 3, 64, 1) == 0
    assert write(bus, 2, 20, 4, 50) == 0  # EEPROM through the Secondary ID is not executed
    assert read(bus, 3, 20, 4) == -SHADOW_MECHANICAL_OFFSET


def test_reverse_mode_and_homing_offset_mirror_positions(chain, bus, clock):
    elbow = chain.servo(4)
    assert read(bus, 4, 132, 4) == 3058 and elbow.joint_angle() == pytest.approx(1.55, abs=1e-3)
    assert write(bus, 4, 10, 1, 0) == 0
    assert read(bus, 4, 132, 4) == 1038 and elbow.joint_angle() == pytest.approx(-1.55, abs=1e-3)
    assert write(bus, 4, 10, 1, 1) == 0
    assert read(bus, 4, 132, 4) == 3058 and elbow.joint_angle() == pytest.approx(1.55, abs=1e-3)
    assert write(bus, 4, 20, 4, 10) == 0
    assert read(bus, 4, 132, 4) == 3048  # offset in the un-reversed frame
    assert write(bus, 1, 20, 4, 10) == 0 and read(bus, 1, 132, 4) == 2058
    assert write(bus, 4, 64, 1, 1) == 0
    assert write(bus, 4, 116, 4, 3000) == 0
    clock.sleep(0.05)
    assert read(bus, 4, 132, 4) == 3000
    assert read(bus, 4, 128, 4) == 0


def test_operating_mode_write_resets_gains_profiles_and_goal_limits(bus):
    for address, size, value in [(84, 2, 100), (80, 2, 7), (78, 2, 5), (112, 4, 900), (108, 4, 90),
                                 (100, 2, 200), (102, 2, 300)]:
        assert write(bus, 2, address, size, value) == 0
    assert write(bus, 2, 38, 2, 1000) == 0
    assert write(bus, 2, 11, 1, 16) == 0
    assert [read(bus, 2, a, s) for a, s in [(84, 2), (80, 2), (78, 2), (112, 4), (108, 4), (100, 2), (102, 2)]] \
        == [800, 0, 100, 0, 0, 885, 1000]


def arrival_bracket(clock, start, poll, arrived):
    """(t1, t2) with the arrival inside: t1 = last time seen not arrived, t2 = first time seen arrived.

    ``poll()`` reads the state; each sample is bracketed by clock readings, so the bounds hold however late
    the real machine schedules a read.
    """
    last_away = first_there = None
    samples = []
    while first_there is None:
        before = clock.now() - start
        state = poll()
        after = clock.now() - start
        samples.append((before, state))
        if arrived(state):
            first_there = after
        else:
            last_away = before
    return last_away, first_there, samples


def test_time_based_move_takes_the_moving_time_and_replans_mid_move(chain, bus, clock):
    port, ph = bus
    setup_interbotix(bus)
    sync = GroupSyncRead(port, ph, 122, 14)
    sync.addParam(1)

    def poll():
        assert sync.txRxPacket() == COMM_SUCCESS
        return (sync.getData(1, 122, 1), sync.getData(1, 123, 1), to_signed(sync.getData(1, 128, 4), 4),
                to_signed(sync.getData(1, 132, 4), 4))

    start = clock.now()
    assert write(bus, 1, 116, 4, 3000) == 0
    away, there, samples = arrival_bracket(clock, start, poll, lambda s: s[0] == 0 and s[3] == 3000)
    assert away < 2.0 * 1.05 and there > 2.0 * 0.95
    mid = [state for t, state in samples if 0.8 < t < 1.2]
    assert mid and all(moving == 1 and status & 0x02 and v > 0 for moving, status, v, _ in mid)
    assert poll()[1] & 0x01  # in position
    positions = [state[3] for _, state in samples]
    assert positions == sorted(positions)

    start = clock.now()
    assert write(bus, 1, 116, 4, 2048) == 0
    clock.sleep(1.0)
    before = read(bus, 1, 132, 4)
    assert write(bus, 1, 116, 4, 3500) == 0  # re-plan from the present state: another 2 s
    after = read(bus, 1, 132, 4)
    replanned = clock.now()
    assert abs(after - before) <= 1  # no jump
    away, there, _ = arrival_bracket(clock, replanned, poll, lambda s: s[0] == 0 and s[3] == 3500)
    assert away < 2.0 * 1.05 and there > 2.0 * 0.95


def test_velocity_based_and_time_based_profiles_match_the_trapezoid():
    move = profile.velocity_based(0.0, 0.0, 0.0, 1000.0, vmax=500.0, amax=1000.0)
    assert move.end == pytest.approx(1000 / 500 + 500 / 1000) and move.kind == profile.TRAPEZOIDAL
    assert move.state(move.end)[0] == 1000.0
    short = profile.velocity_based(0.0, 0.0, 0.0, 100.0, vmax=500.0, amax=1000.0)
    assert short.kind == profile.TRIANGULAR and short.end == pytest.approx(2 * math.sqrt(100 / 1000))
    back = profile.velocity_based(0.0, 0.0, 400.0, -100.0, vmax=500.0, amax=1000.0)
    x, v, _ = back.state(0.4)
    assert v == pytest.approx(0.0, abs=1e-9) and x == pytest.approx(80.0)  # brakes first
    assert back.state(back.end)[0] == -100.0
    timed = profile.time_based(0.0, 0.0, 0.0, 900.0, total=2.0, accel=0.3)
    assert timed.end == pytest.approx(2.0) and timed.state(1.0)[1] == pytest.approx(900 / 1.7)
    replanned = profile.time_based(1.0, 500.0, 300.0, 0.0, total=2.0, accel=1.5)  # accel clamped to 1 s
    assert replanned.end == pytest.approx(3.0) and replanned.state(1.0)[1] == pytest.approx(300.0)


def test_velocity_based_profile_through_the_bus(bus, clock):
    assert write(bus, 6, 112, 4, 50) == 0  # 50 × 0.229 rpm ≈ 782 counts/s
    assert write(bus, 6, 108, 4, 10) == 0  # 10 × 214.577 rpm/min ≈ 2441 counts/s²
    assert write(bus, 6, 64, 1, 1) == 0
    start = clock.now()
    assert write(bus, 6, 116, 4, 3048) == 0
    clock.sleep(0.7)
    assert read(bus, 6, 128, 4) == 50 and read(bus, 6, 123, 1) & 0x30 == 0x30
    away, there, _ = arrival_bracket(clock, start, lambda: read(bus, 6, 122, 1), lambda moving: not moving)
    vmax, amax = 50 * 0.229 * 4096 / 60, 10 * 214.577 * 4096 / 3600
    expected = 1000 / vmax + vmax / amax
    assert away < expected * 1.05 and there > expected * 0.95
    assert read(bus, 6, 132, 4) == 3048


def test_gripper_pwm_moves_with_goal_pwm_and_stalls_on_a_block(chain, bus, clock):
    gripper = chain.servo(7)
    assert write(bus, 7, 11, 1, 16) == 0 and write(bus, 7, 64, 1, 1) == 0
    start = gripper.joint_angle()
    assert write(bus, 7, 100, 2, 250) == 0
    clock.sleep(0.2)
    assert gripper.joint_angle() > start + 0.2 and read(bus, 7, 128, 4) > 0
    assert write(bus, 7, 100, 2, 0) == 0
    gripper.set_stall_limit(0.1)
    assert write(bus, 7, 100, 2, -250) == 0
    clock.sleep(2.0)
    assert gripper.joint_angle() == pytest.approx(0.1, abs=0.002)
    assert read(bus, 7, 128, 4) == 0 and read(bus, 7, 126, 2) < -200  # pushing: load ≈ −28 %
    gripper.set_stall_limit(None)
    clock.sleep(0.5)
    assert gripper.joint_angle() < 0.0
    assert write(bus, 7, 48, 4, 2600) == ACCESS  # EEPROM is locked while torque is on
    assert write(bus, 7, 64, 1, 0) == 0 and write(bus, 7, 48, 4, 2600) == 0
    assert write(bus, 7, 64, 1, 1) == 0 and write(bus, 7, 100, 2, 885) == 0
    clock.sleep(2.0)
    assert read(bus, 7, 132, 4) == 2600  # clamped by Max Position Limit


def test_the_gripper_fingers_stop_at_the_ends_of_their_rails(chain, bus, clock):
    """Driven on past fully open the linkage would close the fingers again (the opening peaks at 90° of horn);
    the fingers' rails stop it at 54 mm open and 10 mm closed, as a stall the driver sees."""
    gripper = chain.servo(7)
    assert write(bus, 7, 11, 1, 16) == 0 and write(bus, 7, 64, 1, 1) == 0
    for pwm, angle in ((885, OPEN_ANGLE), (-885, CLOSED_ANGLE)):
        assert write(bus, 7, 100, 2, pwm) == 0
        clock.sleep(3.0)
        assert gripper.joint_angle() == pytest.approx(angle, abs=0.002)
        assert read(bus, 7, 128, 4) == 0  # standing still against the stop
    assert opening_from_angle(OPEN_ANGLE) == pytest.approx(54.0)
    assert opening_from_angle(CLOSED_ANGLE) == pytest.approx(10.0)


def test_hand_guiding_only_with_torque_off(chain, bus, clock):
    waist, shoulder, shadow = chain.servo(1), chain.servo(2), chain.servo(3)
    waist.move_by_hand(0.5)
    assert read(bus, 1, 132, 4) == round(2048 + 0.5 * 2048 / math.pi)
    assert waist.joint_angle() == pytest.approx(0.5, abs=1e-9)
    before = shadow.joint_angle()
    shoulder.move_by_hand(-1.0)
    assert shadow.joint_angle() - before == pytest.approx(0.8, abs=1e-9)  # mirrored horn, reverse drive mode
    assert write(bus, 1, 64, 1, 1) == 0
    with pytest.raises(ArmLabError, match="servo 1 \\(waist\\)"):
        waist.move_by_hand(0.0)
    clock.sleep(0.05)
    assert waist.joint_angle() == pytest.approx(0.5, abs=2e-3)  # holds


def test_dropped_and_corrupted_replies_are_comm_errors_never_wrong_data(chain, bus):
    port, ph = bus
    chain.set_reply_faults(drop=0.3, corrupt=0.3, seed=7)
    results = []
    for _ in range(40):
        value, comm, _error = ph.read4ByteTxRx(port, 2, 132)
        results.append(comm)
        if comm == COMM_SUCCESS:
            assert value == 875
    assert {COMM_SUCCESS, COMM_RX_TIMEOUT, COMM_RX_CORRUPT} <= set(results)
    chain.set_reply_faults(drop=0.1, corrupt=0.1, seed=3)
    sync = GroupSyncRead(port, ph, 126, 12)
    for dxl_id in (1, 2, 4):
        sync.addParam(dxl_id)
    outcomes = set()
    for _ in range(15):
        comm = sync.txRxPacket()
        outcomes.add(comm)
        if comm == COMM_SUCCESS:
            assert [sync.getData(i, 132, 4) for i in (1, 2, 4)] == [2048, 875, 3058]
    assert COMM_SUCCESS in outcomes and len(outcomes) > 1
    chain.set_reply_faults(drop=0.0)
    assert read(bus, 2, 132, 4) == 875


def test_hardware_error_sets_alert_and_clears_torque_until_reboot(chain, bus):
    port, ph = bus
    for address, size, value in [(10, 1, 4), (112, 4, 2000), (65, 1, 1)]:
        assert write(bus, 1, address, size, value) == 0
    assert write(bus, 1, 64, 1, 1) == 0
    chain.servo(1).inject_hardware_error(0x20)
    value, comm, error = ph.read1ByteTxRx(port, 1, 70)
    assert comm == COMM_SUCCESS and value == 0x20 and error & ALERT_BIT
    assert "Hardware error" in ph.getRxPacketError(error)
    assert read_raw(bus, 1, 64) == 0
    assert write(bus, 1, 64, 1, 1) & 0x7F == ACCESS  # cannot re-enable torque
    assert ph.reboot(port, 1)[0] == COMM_SUCCESS
    assert [read(bus, 1, a, s) for a, s in [(70, 1), (64, 1), (112, 4), (65, 1), (100, 2)]] == [0, 0, 0, 0, 885]
    assert read(bus, 1, 10, 1) == 4  # EEPROM survives
    assert write(bus, 1, 64, 1, 1) == 0
    chain.servo(6).inject_hardware_error(0x01)  # not in Shutdown (52): alert, torque stays
    assert write(bus, 6, 64, 1, 1) == ALERT_BIT and read_raw(bus, 6, 64) == 1


def read_raw(bus, dxl_id, address):
    """One byte, ignoring the status error byte (for servos whose Alert is set)."""
    port, ph = bus
    value, comm, _error = ph.read1ByteTxRx(port, dxl_id, address)
    assert comm == COMM_SUCCESS
    return value


def test_reboot_through_the_secondary_id_reboots_the_shadow(bus):
    setup_interbotix(bus)
    assert read(bus, 3, 64, 1) == 1
    port, ph = bus
    assert ok(ph.reboot(port, 2)) is None
    assert read(bus, 3, 64, 1) == 0 and read(bus, 3, 112, 4) == 0
    assert read(bus, 3, 12, 1) == 2


def test_status_return_level_and_unresponsive_servos(chain, bus, clock):
    port, ph = bus
    ph.write1ByteTxOnly(port, 5, 68, 1)
    assert ph.write1ByteTxRx(port, 5, 65, 1)[0] == COMM_RX_TIMEOUT  # no reply to writes, but done
    assert read(bus, 5, 65, 1) == 1
    ph.write1ByteTxOnly(port, 5, 68, 0)
    clock.sleep(0.01)
    assert ph.read1ByteTxRx(port, 5, 65)[1] == COMM_RX_TIMEOUT
    assert ok(ph.ping(port, 5)) == XL430_W250
    chain.servo(6).set_responsive(False)
    assert ph.ping(port, 6)[1] == COMM_RX_TIMEOUT
    chain.servo(6).set_responsive(True)
    assert ok(ph.ping(port, 6)) == XL430_W250


def test_reg_write_waits_for_action(bus, clock):
    port, ph = bus
    assert ph.regWriteTxRx(port, 1, 65, 1, [1]) == (COMM_SUCCESS, 0)
    assert read(bus, 1, 65, 1) == 0 and read(bus, 1, 69, 1) == 1
    ph.action(port, 0xFE)
    clock.sleep(0.01)
    assert read(bus, 1, 65, 1) == 1 and read(bus, 1, 69, 1) == 0


def test_bulk_read_and_bulk_write_across_models(bus):
    port, ph = bus
    writer = GroupBulkWrite(port, ph)
    writer.addParam(2, 65, 1, [1])
    writer.addParam(6, 84, 2, list((777).to_bytes(2, "little")))
    assert writer.txPacket() == COMM_SUCCESS
    reader = GroupBulkRead(port, ph)
    reader.addParam(2, 132, 4)
    reader.addParam(6, 84, 2)
    reader.addParam(7, 144, 3)
    assert reader.txRxPacket() == COMM_SUCCESS
    assert reader.getData(2, 132, 4) == 875 and reader.getData(6, 84, 2) == 777
    assert reader.getData(7, 144, 2) == 120
    assert read(bus, 2, 65, 1) == 1


def test_driver_rate_sync_reads_all_answer(bus):
    port, ph = bus
    setup_interbotix(bus)
    sync = GroupSyncRead(port, ph, 126, 12)
    for dxl_id in (1, 2, 4, 5, 6, 7):
        sync.addParam(dxl_id)
    for _ in range(300):
        assert sync.txRxPacket() == COMM_SUCCESS
    assert [sync.getData(i, 132, 4) for i in (1, 2, 4, 5, 6)] == [2048, 875, 3058, 2570, 2048]


def test_unplug_breaks_the_port_and_replug_restores_it_at_the_same_path(chain, bus, clock):
    port, ph = bus
    assert write(bus, 1, 65, 1, 1) == 0
    path = chain.port_name
    chain.unplug()
    assert not os.path.exists(path)
    with pytest.raises((OSError, termios.error)):  # what pyserial raises on a vanished tty (SerialException is one)
        ph.read1ByteTxRx(port, 1, 65)
    with pytest.raises(serial.SerialException):
        PortHandler(path).openPort()
    chain.replug()
    assert chain.port_name == path
    fresh = clocked_port(path, clock)
    assert fresh.openPort()
    try:
        assert read((fresh, ph), 1, 65, 1) == 1  # servo state survived
    finally:
        fresh.closePort()


def test_temperature_rises_slowly_while_the_gripper_squeezes(clock):
    with rx200_chain(clock) as chain:
        port = clocked_port(chain.port_name, clock)
        assert port.openPort()
        bus = (port, PacketHandler(2.0))
        gripper = chain.servo(7)
        gripper.set_stall_limit(gripper.joint_angle())
        assert write(bus, 7, 11, 1, 16) == 0 and write(bus, 7, 100, 2, 0) == 0  # PWM mode sets Goal PWM 885
        assert write(bus, 7, 64, 1, 1) == 0
        start = read(bus, 7, 146, 1)
        began = clock.now()
        assert write(bus, 7, 100, 2, -885) == 0
        clock.sleep(30.0)
        warm = read(bus, 7, 146, 1)
        elapsed = clock.now() - began
        clock.sleep(900.0)
        hot, load, volts = read(bus, 7, 146, 1), read(bus, 7, 126, 2), read(bus, 7, 144, 2)
        port.closePort()
    assert start == 30 and warm - start <= 1 + elapsed * 0.15  # slowly: at most about 0.15 °C/s
    assert 60 < hot < 72  # well above ambient, below the XL430's 72 °C limit
    assert load == -1000 and 110 < volts < 120


def test_a_packet_with_a_bad_crc_gets_a_crc_error_status_and_is_not_executed(bus, clock):
    packet = bytearray(build_packet(1, 0x03, bytes([65, 0, 1])))
    packet[-1] ^= 0x55
    got = replies_to(bus, lambda p, h: p.writePort(bytes(packet)), clock)
    assert [(s.dxl_id, s.params[0]) for s in got] == [(1, 0x03)]
    assert read(bus, 1, 65, 1) == 0


def test_factory_reset_keeps_the_id_when_asked(bus):
    port, ph = bus
    assert write(bus, 6, 10, 1, 5) == 0 and write(bus, 6, 65, 1, 1) == 0
    assert ph.factoryReset(port, 6, 0x02) == (COMM_SUCCESS, 0)
    assert read(bus, 6, 10, 1) == 0 and read(bus, 6, 65, 1) == 0 and read(bus, 6, 7, 1) == 6
