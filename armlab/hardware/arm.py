"""The RX200 driver: Interbotix V2 start-up, checked position commands, joint state at 100 Hz, gripper, e-stop.

Servos (Interbotix ``rx200.yaml``): 1 waist, 2 shoulder, 3 shoulder shadow (Secondary ID 2, reversed),
4 elbow, 5 wrist_angle, 6 wrist_rotate, 7 gripper. Angles are in each joint's frame (rad, 0 = home, the
reversal of elbow and wrist_angle is done by the servos' Drive Mode), velocities rad/s, gripper opening mm.

Start-up follows the Interbotix driver: ping, torque off, EEPROM values in YAML order, shadow homing offset,
operating modes (arm: position with a time-based profile; gripper: PWM), profile registers after the mode,
torque on. Unlike Interbotix it writes Goal Position = Present Position and Goal PWM = 0 before any torque
on, so nothing moves; it reboots servos found in error at start-up, and restores every RAM setting after a
reboot or a reconnect. Under reply loss the whole start-up is run again, up to ``START_ATTEMPTS`` times. Goal
positions are always inside each servo's Min/Max Position Limit (a servo refuses a goal one count beyond).

A background thread sync-reads position, velocity and effort of IDs 1, 2, 4, 5, 6, 7 at ``state_rate_hz``
(clock time) and temperature, voltage and Hardware Error Status of every servo at ``health_rate_hz``. A failed
read is counted and publishes nothing, so the latest ``JointState`` is always a real measurement (check its
``timestamp``). The same thread stops the gripper's PWM at the finger limits or when it stalls.

The same thread keeps the arm safe without anyone calling again. An e-stop is a state (``EStopProgress``), not
a message: one Sync Write of Torque Enable = 0 goes out at once, then the thread writes it to every servo that
has not confirmed it (a direct write's status packet is the confirmation) until it does — after a reconnect
too — and ``status`` says which servos have; only ``torque_on`` ends it. When the serial port is lost the thread
reopens it every ``RECONNECT_PERIOD`` s of clock time (commands are refused meanwhile, saying so) and restores
the servos' RAM, keeping the torque off during an e-stop.
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass, field, replace

import numpy as np

from armlab.clock import Clock, WallClock
from armlab.errors import HardwareError, UnreachableError
from armlab.hardware.control_table import (
    CURRENT_MA_PER_UNIT,
    LOAD_PERCENT_PER_UNIT,
    VELOCITY_RAD_S_PER_UNIT,
    VOLTAGE_V_PER_UNIT,
    XM430_W350,
    load_register_name,
    position_to_radians,
    radians_to_position,
)
from armlab.hardware.dynamixel import DynamixelBus, PingInfo, PortLostError, ServoError, hardware_error_names
from armlab.kinematics.collision import self_collision
from armlab.kinematics.geometry import JOINT_LOWER, JOINT_NAMES, JOINT_UPPER, VELOCITY_LIMIT
from armlab.kinematics.gripper import MAX_OPENING, MIN_OPENING, opening_from_angle

log = logging.getLogger(__name__)

SERVO_NAMES = {
    1: "waist",
    2: "shoulder",
    3: "shoulder_shadow",
    4: "elbow",
    5: "wrist_angle",
    6: "wrist_rotate",
    7: "gripper",
}
ALL_IDS = tuple(SERVO_NAMES)
ARM_IDS = (1, 2, 4, 5, 6)
"""Servo of each joint in JOINT_NAMES order; goal positions are sync-written to these (the shadow follows 2)."""
MASTER_ID, SHADOW_ID, GRIPPER_ID = 2, 3, 7
POSITION_IDS = (1, 2, 3, 4, 5, 6)
STATE_IDS = ARM_IDS + (GRIPPER_ID,)

# (ID, Drive_Mode, Min_Position_Limit, Max_Position_Limit, Secondary_ID) from Interbotix rx200.yaml.
_EEPROM_ROWS = (
    (1, 0, 0, 4095, 255),
    (2, 0, 819, 3333, 255),
    (3, 1, 819, 3333, 2),
    (4, 1, 819, 3106, 255),
    (5, 1, 910, 3447, 255),
    (6, 0, 0, 4095, 255),
    (7, 0, 0, 4095, 255),
)
EEPROM_CONFIG = {
    sid: {
        "Return_Delay_Time": 0,
        "Drive_Mode": drive,
        "Velocity_Limit": 131,
        "Min_Position_Limit": low,
        "Max_Position_Limit": high,
        "Secondary_ID": secondary,
    }
    for sid, drive, low, high, secondary in _EEPROM_ROWS
}
"""EEPROM written at start-up, per servo in Interbotix YAML order (ID and Baud_Rate are not written)."""
POSITION_LIMITS = {sid: (regs["Min_Position_Limit"], regs["Max_Position_Limit"]) for sid, regs in EEPROM_CONFIG.items()}
"""Servo ID → (Min, Max Position Limit) in counts, as start-up writes them; every goal is kept inside."""

POSITION_MODE, PWM_MODE = 3, 16
REVERSE_BIT, TIME_PROFILE_BIT = 0x01, 0x04
HOMING_OFFSET_LIMIT = 1024
"""Position mode ignores a Homing Offset beyond ±1024 counts."""
DEFAULT_MOVING_TIME, DEFAULT_ACCEL_TIME = 2.0, 0.3
"""Interbotix defaults (s); as time-based profile registers Profile_Velocity 2000 ms, Profile_Acceleration 300 ms."""
MAX_PROFILE_MS = 32737
JOINT_STATE_REGISTERS = ("Present_Current", "Present_Position")
JOINT_STATE_SPARE_BYTES = 2
"""The Interbotix joint-state read: Present Current (Present Load on an XL430), Velocity and Position, and 2 spare
bytes after them, as ROBOTIS's workbench reads them."""

GRIPPER_PWM_LOWER, GRIPPER_PWM_UPPER = 150, 350
"""Interbotix gripper effort range: PWM = lower + pressure·(upper − lower)."""
GRIPPER_LIMIT_MARGIN_MM = 0.5
"""The gripper counts as at a finger limit within this distance (mm) of MIN_OPENING / MAX_OPENING."""
GRIPPER_STALL_SPEED = 0.05
"""Gripper servo speed (rad/s) below which it is standing still."""
GRIPPER_STALL_TIME = 0.15
"""How long (s) the gripper must stand still short of a limit to count as stalled on an object."""
GRIPPER_START_GRACE = 0.1
"""Time (s) after a gripper command before a stall can be declared (it has to get going)."""
REBOOT_TIMEOUT = 3.0
"""How long (s) a rebooted servo may take to answer pings again."""
MISSING_AFTER_FAILURES = 5
"""Consecutive failed state reads after which each servo is pinged to name the missing one."""
FRESH_STATE_PERIODS = 5
"""A state younger than this many read periods counts as the measured position for command checks."""
STATE_WAIT_PERIODS = 50
"""How many read periods a command waits for a fresh state when the latest is older than that."""
CATCH_UP_PERIODS = 10
"""A read cycle that overran (retries after a lost reply) is made up by reading back to back, at most this many."""
START_ATTEMPTS = 3
"""How many times the whole start-up is run before it gives up (every transaction in it has its own retries)."""
RECONNECT_PERIOD = 1.0
"""Clock seconds between the state thread's attempts to reopen a lost serial port."""


def _profile_ms(moving_time: float, accel_time: float) -> tuple[int, int]:
    """Time-based profile registers (Profile_Velocity, Profile_Acceleration) in ms for times in s."""
    return int(round(moving_time * 1000)), int(round(accel_time * 1000))


@dataclass(frozen=True)
class ServoHealth:
    """Slowly polled condition of one servo: temperature (°C), input voltage (V), Hardware Error Status bits."""

    servo_id: int
    joint: str
    temperature_c: float
    voltage_v: float
    hardware_error: int

    @property
    def error_names(self) -> list[str]:
        return hardware_error_names(self.hardware_error)


@dataclass(frozen=True)
class JointState:
    """One measurement of the arm (a successful sync read, never a stale or partial one).

    ``timestamp`` is the clock time (s) when the read completed. Arrays are in JOINT_NAMES order: positions
    rad, velocities rad/s, efforts in ``effort_units`` ("mA" for an XM430's Present Current, "%" of maximum
    torque for an XL430's Present Load). ``health`` (servos 1-7, polled at a lower rate, ``health_timestamp``)
    is empty until the first poll.
    """

    timestamp: float
    seq: int
    positions: np.ndarray
    velocities: np.ndarray
    efforts: np.ndarray
    effort_units: tuple[str, ...]
    gripper_angle: float
    gripper_velocity: float
    gripper_effort: float
    gripper_effort_unit: str
    gripper_opening_mm: float
    health: tuple[ServoHealth, ...] = ()
    health_timestamp: float | None = None

    def __post_init__(self):
        for name in ("positions", "velocities", "efforts"):
            array = np.array(getattr(self, name), dtype=float)
            array.flags.writeable = False
            object.__setattr__(self, name, array)

    def health_of(self, servo_id: int) -> ServoHealth | None:
        return next((h for h in self.health if h.servo_id == servo_id), None)


@dataclass(frozen=True)
class ReadStats:
    """Counters of the state thread: read cycles tried, states published, cycles that failed."""

    cycles: int
    updates: int
    failures: int
    health_failures: int
    last_error: str


@dataclass(frozen=True)
class EStopProgress:
    """An e-stop in force: the servos (IDs) that have confirmed Torque Enable = 0 since it began, and those that
    have failed to answer at least once."""

    confirmed: frozenset[int] = frozenset()
    unanswered: frozenset[int] = frozenset()

    @property
    def pending(self) -> tuple[int, ...]:
        """The servos still to confirm, by ID."""
        return tuple(sid for sid in ALL_IDS if sid not in self.confirmed)


@dataclass(frozen=True)
class _Reconnection:
    """The state thread reopening a lost port: when it tries next (clock s), attempts so far, the last failure."""

    next_try: float
    attempts: int = 0
    error: str = ""


@dataclass
class _GripperMotion:
    direction: int
    started: float
    still_since: float | None = None


@dataclass
class _Counters:
    cycles: int = 0
    updates: int = 0
    failures: int = 0
    health_failures: int = 0
    consecutive: int = 0
    last_error: str = ""
    missing: list[int] = field(default_factory=list)


class RX200Driver:
    """The RX200 arm on a Dynamixel bus (a U2D2 port or the virtual chain's pty).

    ``start()`` runs the start-up sequence (up to ``start_attempts`` times) and the driver's threads; ``stop()``
    ends them and closes the port. Commands may come from any thread; ``estop()`` overtakes routine bus traffic.
    """

    def __init__(
        self,
        port_name: str,
        clock: Clock | None = None,
        *,
        state_rate_hz: float = 100.0,
        health_rate_hz: float = 2.0,
        latency_ms: float | None = None,
        retries: int = 2,
        start_attempts: int = START_ATTEMPTS,
    ):
        self.clock = clock or WallClock()
        self.bus = DynamixelBus(port_name, names=SERVO_NAMES, retries=retries, latency_ms=latency_ms, clock=self.clock)
        self.state_period = 1.0 / state_rate_hz
        self.health_period = 1.0 / health_rate_hz
        self.start_attempts = start_attempts
        self.servos: dict[int, PingInfo] = {}
        self._state: JointState | None = None
        self._health: tuple[ServoHealth, ...] = ()
        self._health_time: float | None = None
        self._hardware_errors: dict[int, int] = {}
        self._error_epoch = 0
        self._counters = _Counters()
        self._profile: tuple[int, int] | None = None
        self._torque_on = False
        self._estop: EStopProgress | None = None
        self._estops = 0
        """E-stops so far: a torque on asked for before the latest one is refused (``torque_on``)."""
        self._estop_lock = self.clock.lock()
        """Held (never across bus traffic) while the e-stop state changes."""
        self._torque_lock = self.clock.lock()
        """Held while the state thread re-sends an e-stop's torque off and while an e-stop ends, so that no stale
        torque off lands once the torque is on again."""
        self._estop_wanted = self.clock.event()
        """Set by ``estop(wait=False)`` for the e-stop thread to send the broadcast."""
        self._reconnection: _Reconnection | None = None
        self._gripper: _GripperMotion | None = None
        self._gripper_status = "idle"
        self._command_lock = self.clock.lock()
        self._gripper_lock = self.clock.lock()
        """Held while deciding on and writing the gripper's PWM (commands and the state thread's stops)."""
        self._stop = threading.Event()
        self._thread = None
        self._estop_thread = None

    # --- life cycle -----------------------------------------------------------------------------------------

    def start(self) -> RX200Driver:
        """Open the port, configure every servo as Interbotix does (no motion), start the state and e-stop threads.

        Every transaction has its own retries, yet under heavy reply loss one of the hundred or so can still
        fail; the whole start-up is then run again, up to ``start_attempts`` times, before the last failure is
        raised (a ServoError naming it and how many attempts failed).
        """
        self.bus.open()
        try:
            self._start_up_retried()
        except BaseException:
            self.bus.close()
            raise
        self._stop.clear()
        self._estop_wanted.clear()
        self._thread = self.clock.thread(self._run, "rx200-state")
        self._estop_thread = self.clock.thread(self._run_estops, "rx200-estop")
        self._thread.start()
        self._estop_thread.start()
        return self

    def stop(self) -> None:
        """Stop the driver's threads and close the port (servos keep their torque state)."""
        self._stop.set()
        self._estop_wanted.set()
        for thread in (self._thread, self._estop_thread):
            if thread is not None:
                thread.join(timeout=5.0)
        self._thread = self._estop_thread = None
        self.bus.close()

    def __enter__(self) -> RX200Driver:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    def _start_up_retried(self) -> None:
        for attempt in range(1, self.start_attempts + 1):
            try:
                self._start_up()
                return
            except PortLostError:
                raise
            except ServoError as exc:
                if attempt < self.start_attempts:
                    log.warning("RX200 start-up attempt %d of %d failed, starting again: %s", attempt,
                                self.start_attempts, exc)
                elif attempt == 1:
                    raise
                else:
                    raise ServoError(f"RX200 start-up failed {attempt} times in a row; the last time: {exc}",
                                     servo_id=exc.servo_id, joint=exc.joint) from exc

    def _start_up(self) -> None:
        bus = self.bus
        for sid in ALL_IDS:
            self.servos[sid] = bus.ping(sid, retries=2)
        faulted = [sid for sid in ALL_IDS if bus.read(sid, "Hardware_Error_Status", ignore_alert=True)]
        if faulted:
            log.warning("rebooting servos %s: hardware error left from before", faulted)
            self._reboot(faulted)
        for sid in ALL_IDS:
            bus.write(sid, "Torque_Enable", 0)
        for sid, registers in EEPROM_CONFIG.items():
            for name, value in registers.items():
                bus.write(sid, name, value)
        self._calibrate_shadow()
        for sid in POSITION_IDS:
            self._set_drive_mode_bit(sid, TIME_PROFILE_BIT, True)
            bus.write(sid, "Operating_Mode", POSITION_MODE)
        self._write_profiles(*_profile_ms(DEFAULT_MOVING_TIME, DEFAULT_ACCEL_TIME))
        self._set_drive_mode_bit(GRIPPER_ID, TIME_PROFILE_BIT, False)
        bus.write(GRIPPER_ID, "Operating_Mode", PWM_MODE)
        self._enable_torque()

    def _calibrate_shadow(self) -> None:
        """Homing Offset of the shadow so that it reads what the master reads (reverse mode: HO = s − m)."""
        bus = self.bus
        master = bus.read(MASTER_ID, "Present_Position")
        bus.write(SHADOW_ID, "Homing_Offset", 0)
        shadow = bus.read(SHADOW_ID, "Present_Position")
        reverse = bus.read(SHADOW_ID, "Drive_Mode") & REVERSE_BIT
        offset = shadow - master if reverse else master - shadow
        if abs(offset) > HOMING_OFFSET_LIMIT:
            raise ServoError(
                f"{bus.label(SHADOW_ID)}: it is {offset} counts away from {bus.label(MASTER_ID)}, beyond the "
                f"±{HOMING_OFFSET_LIMIT} a homing offset can correct; check the shoulder horns are mounted right.",
                servo_id=SHADOW_ID,
                joint=SERVO_NAMES[SHADOW_ID],
            )
        bus.write(SHADOW_ID, "Homing_Offset", offset)

    def _set_drive_mode_bit(self, sid: int, bit: int, on: bool) -> None:
        """Read-modify-write one Drive Mode bit, keeping the direction bit."""
        mode = self.bus.read(sid, "Drive_Mode")
        wanted = mode | bit if on else mode & ~bit
        if wanted != mode:
            self.bus.write(sid, "Drive_Mode", wanted)

    def _write_profiles(self, velocity_ms: int, accel_ms: int) -> None:
        """Time-based profile of every position servo: Profile Velocity = move time, Acceleration = ramp (ms)."""
        self._profile = None
        for sid in POSITION_IDS:
            self.bus.write(sid, "Profile_Velocity", velocity_ms)
            self.bus.write(sid, "Profile_Acceleration", accel_ms)
        self._profile = (velocity_ms, accel_ms)

    def _enable_torque(self, *, end_estop: bool = False, estops_seen: int | None = None) -> None:
        """Torque on without motion: goals set to the present positions and the gripper's PWM to 0 first.

        ``end_estop`` ends an e-stop first (``torque_on``), unless another e-stop came after the ``estops_seen``-th
        (the torque on was asked for before it). During an e-stop, or if one begins meanwhile, it is abandoned
        (HardwareError) before the next servo's torque goes on.
        """
        bus = self.bus
        if end_estop:
            with self._torque_lock, self._estop_lock:
                if estops_seen is not None and estops_seen != self._estops:
                    raise HardwareError("torque on cancelled: the emergency stop was pressed after it was asked "
                                        "for; press Initialize again to resume.")
                self._estop = None
        for sid in POSITION_IDS:
            bus.write(sid, "Goal_Position", bus.read(sid, "Present_Position"))
        bus.write(GRIPPER_ID, "Goal_PWM", 0)
        for sid in ALL_IDS:
            if self.estopped:
                raise HardwareError("torque on abandoned: the arm is e-stopped; turn torque on again to resume.")
            bus.write(sid, "Torque_Enable", 1)
        self._gripper = None
        self._gripper_status = "idle"
        self._torque_on = True

    def _restore_ram(self) -> None:
        """Re-write every RAM setting a reboot or power loss resets: profiles, gripper PWM, and the torque unless
        the arm is e-stopped."""
        self._write_profiles(*(self._profile or _profile_ms(DEFAULT_MOVING_TIME, DEFAULT_ACCEL_TIME)))
        if not self.estopped:
            self._enable_torque()

    # --- state ----------------------------------------------------------------------------------------------

    @property
    def state(self) -> JointState | None:
        """The latest measurement (never blocks); None before the first successful read."""
        return self._state

    def next_state(self, timeout: float = 1.0) -> JointState:
        """Wait (clock time, s) for a measurement newer than the current one."""
        seq = self._state.seq if self._state else -1
        deadline = self.clock.now() + timeout
        while self.clock.now() < deadline:
            state = self._state
            if state is not None and state.seq > seq:
                return state
            self.clock.sleep(self.state_period / 4)
        raise HardwareError(f"no joint state for {timeout:.2f} s: {self.status}")

    def stats(self) -> ReadStats:
        """Counters of the state thread so far."""
        c = self._counters
        return ReadStats(c.cycles, c.updates, c.failures, c.health_failures, c.last_error)

    @property
    def hardware_errors(self) -> dict[int, int]:
        """Servo ID → Hardware Error Status bits, for servos reporting an error."""
        return {sid: bits for sid, bits in self._hardware_errors.items() if bits}

    @property
    def torque_enabled(self) -> bool:
        return self._torque_on and not self.estopped

    @property
    def estopped(self) -> bool:
        """True from an e-stop until ``torque_on``."""
        return self._estop is not None

    @property
    def estop_progress(self) -> EStopProgress | None:
        """The e-stop in force (which servos have confirmed torque off), or None."""
        return self._estop

    @property
    def estop_status(self) -> str:
        """'' unless e-stopped, else which servos have confirmed torque off and which are being retried, e.g.
        'torque off confirmed by 6 of 7 servos; retrying servo 4 (elbow)'."""
        progress = self._estop
        if progress is None:
            return ""
        pending = progress.pending
        if not pending:
            return f"torque off confirmed by all {len(ALL_IDS)} servos"
        retrying = "every servo" if len(pending) == len(ALL_IDS) else ", ".join(map(self.bus.label, pending))
        return f"torque off confirmed by {len(progress.confirmed)} of {len(ALL_IDS)} servos; retrying {retrying}"

    @property
    def link_status(self) -> str:
        """'' while the serial port works, else what is wrong with it and that the state thread reconnects."""
        attempt = self._reconnection
        lost = self.bus.lost
        if attempt is None and not lost:
            return ""
        every = f"every {RECONNECT_PERIOD:g} s"
        if attempt is not None and attempt.error and not lost:
            return f"serial port {self.bus.port_name} is back but {attempt.error.rstrip('.')}; reconnecting {every}"
        tried = f" ({attempt.attempts} tried)" if attempt is not None and attempt.attempts else ""
        return f"{self.bus.lost_description}; reconnecting {every}{tried}"

    @property
    def status(self) -> str:
        """One line for the status bar: what is wrong and what to do, or 'ok'."""
        link = self.link_status
        progress = self._estop
        if progress is not None:
            advice = link or ("" if progress.pending else "turn torque on to resume")
            return "; ".join(part for part in (f"e-stopped: {self.estop_status}", advice) if part)
        if link:
            return link
        try:
            self.bus.check_open()
        except ServoError as exc:
            return str(exc)
        if self.hardware_errors:
            return "; ".join(str(self.bus.hardware_error(sid, bits)) for sid, bits in self.hardware_errors.items())
        if self._counters.missing:
            names = ", ".join(self.bus.label(sid) for sid in self._counters.missing)
            if self.bus.simulated:
                return f"{names} not answering (in simulation: a fault of the simulated chain, no cable to check)"
            return f"{names} not answering — check its power and daisy-chain cable"
        if not self._torque_on:
            return "torque off: the arm can be moved by hand"
        return "ok"

    def _run(self) -> None:
        next_cycle = next_health = self.clock.now()
        while not self._stop.is_set():
            now = self.clock.now()
            if self._supervise(now):
                self._cycle(now >= next_health)
                if now >= next_health:
                    next_health = now + self.health_period
            next_cycle += self.state_period
            delay = next_cycle - self.clock.now()
            if delay > 0:
                self.clock.sleep(delay)
            elif delay < -CATCH_UP_PERIODS * self.state_period:
                next_cycle = self.clock.now()  # too far behind: give up the missed slots

    def _supervise(self, now: float) -> bool:
        """Keep the port and the e-stop going; True when the joint state can be read."""
        try:
            linked = self._keep_linked(now)
            self._confirm_estop()
        except Exception as exc:  # the thread must survive anything; the log keeps the traceback
            self._counters.last_error = f"arm supervision failed: {exc}"
            log.exception("arm supervision failed")
            return False
        return linked

    def _keep_linked(self, now: float) -> bool:
        """Notice a lost port and reopen it every RECONNECT_PERIOD s; True while the port works."""
        if self._reconnection is None:
            if not self.bus.lost:
                return True
            log.warning("%s; reconnecting every %g s", self.bus.lost_description, RECONNECT_PERIOD)
            self._reconnection = _Reconnection(next_try=now + RECONNECT_PERIOD)
            return False
        if now < self._reconnection.next_try:
            return False
        with self._command_lock:
            attempt = self._reconnection
            if attempt is None or not (self.bus.lost or attempt.error):  # reconnected by a call meanwhile
                self._reconnection = None
                return True
            try:
                self._reopen()
            except HardwareError as exc:
                self._reconnection = _Reconnection(now + RECONNECT_PERIOD, attempt.attempts + 1, str(exc))
                return False
        log.info("serial port %s reconnected after %d attempt(s)", self.bus.port_name, attempt.attempts + 1)
        return True

    def _cycle(self, poll_health: bool) -> None:
        c = self._counters
        c.cycles += 1
        try:
            state = self._read_state()
        except ServoError as exc:
            c.failures += 1
            c.consecutive += 1
            c.last_error = str(exc)
            if not isinstance(exc, PortLostError) and c.consecutive % MISSING_AFTER_FAILURES == 0:
                self._find_missing()
            return
        except Exception as exc:  # the thread must survive anything; the log keeps the traceback
            c.failures += 1
            c.last_error = f"joint state read failed: {exc}"
            log.exception("joint state read failed")
            return
        c.updates += 1
        c.consecutive = 0
        c.missing = []
        if poll_health:
            self._poll_health()
        try:
            self._gripper_step(state)
        except ServoError as exc:
            c.last_error = f"gripper stop failed (retried next cycle): {exc}"

    def _read_state(self) -> JointState:
        data = self.bus.sync_read(STATE_IDS, *JOINT_STATE_REGISTERS, spare_bytes=JOINT_STATE_SPARE_BYTES)
        now = self.clock.now()
        efforts, units = [], []
        for sid in STATE_IDS:
            raw = data[sid][load_register_name(self.bus.models[sid])]
            if self.bus.models[sid] == XM430_W350:
                efforts.append(raw * CURRENT_MA_PER_UNIT)
                units.append("mA")
            else:
                efforts.append(raw * LOAD_PERCENT_PER_UNIT)
                units.append("%")
        angles = [position_to_radians(data[sid]["Present_Position"]) for sid in STATE_IDS]
        speeds = [data[sid]["Present_Velocity"] * VELOCITY_RAD_S_PER_UNIT for sid in STATE_IDS]
        previous = self._state
        state = JointState(
            timestamp=now,
            seq=previous.seq + 1 if previous else 0,
            positions=angles[:5],
            velocities=speeds[:5],
            efforts=efforts[:5],
            effort_units=tuple(units[:5]),
            gripper_angle=angles[5],
            gripper_velocity=speeds[5],
            gripper_effort=efforts[5],
            gripper_effort_unit=units[5],
            gripper_opening_mm=opening_from_angle(angles[5]),
            health=self._health,
            health_timestamp=self._health_time,
        )
        self._state = state
        return state

    def _poll_health(self) -> None:
        epoch = self._error_epoch
        try:
            power = self.bus.sync_read(ALL_IDS, "Present_Input_Voltage", "Present_Temperature")
            errors = self.bus.sync_read(ALL_IDS, "Hardware_Error_Status")
        except ServoError:
            self._counters.health_failures += 1
            return
        self._health = tuple(
            ServoHealth(
                sid,
                SERVO_NAMES[sid],
                float(power[sid]["Present_Temperature"]),
                power[sid]["Present_Input_Voltage"] * VOLTAGE_V_PER_UNIT,
                errors[sid]["Hardware_Error_Status"],
            )
            for sid in ALL_IDS
        )
        self._health_time = self.clock.now()
        if epoch == self._error_epoch:  # a reboot meanwhile makes these bits stale
            self._hardware_errors = {h.servo_id: h.hardware_error for h in self._health}
        if self.hardware_errors:
            self._gripper = None

    def _find_missing(self) -> None:
        """Ping each servo once to name the ones that stopped answering."""
        missing = []
        for sid in STATE_IDS:
            try:
                self.bus.ping(sid, retries=0)
            except PortLostError:
                return
            except ServoError:
                missing.append(sid)
        self._counters.missing = missing

    # --- commands -------------------------------------------------------------------------------------------

    def _check_link(self) -> None:
        """Refuse commands (PortLostError saying so) while the port is lost or being reconnected."""
        link = self.link_status
        if link:
            raise PortLostError(f"command refused: {link}.")
        self.bus.check_open()

    def _check_ready(self) -> None:
        """Refuse commands while the port is lost, a servo is in error, the arm is e-stopped or torque is off."""
        self._check_link()
        if self.hardware_errors:
            sid, bits = next(iter(self.hardware_errors.items()))
            raise self.bus.hardware_error(sid, bits, "command refused")
        if self.estopped:
            raise HardwareError("command refused: the arm is e-stopped (torque off); turn torque on to resume.")
        if not self._torque_on:
            raise HardwareError("command refused: torque is off; turn torque on first.")

    def measured_positions(self) -> np.ndarray:
        """The arm's joint angles (rad): the latest state if fresh, else the next one (or a read if stopped)."""
        state = self._state
        if state is not None and self.clock.now() - state.timestamp <= FRESH_STATE_PERIODS * self.state_period:
            return state.positions.copy()
        if self._thread is not None:
            return self.next_state(timeout=STATE_WAIT_PERIODS * self.state_period).positions.copy()
        data = self.bus.sync_read(ARM_IDS, "Present_Position")
        return np.array([position_to_radians(data[sid]["Present_Position"]) for sid in ARM_IDS])

    def check_command(self, q, moving_time: float, accel_time: float) -> np.ndarray:
        """Validate a joint command; returns it as an array or raises UnreachableError saying why.

        Every angle must lie within the joint limits, the pose must keep the arm out of its own base and
        shoulder (``kinematics.collision``), and |Δq| / moving_time (from the measured position) within each
        joint's speed limit. The accel time must be at most half the moving time.
        """
        q = np.asarray(q, dtype=float)
        if q.shape != (5,) or not np.all(np.isfinite(q)):
            raise UnreachableError(f"a joint command needs 5 finite angles ({', '.join(JOINT_NAMES)}), got {q}.")
        if not 0 < moving_time * 1000 <= MAX_PROFILE_MS:
            raise UnreachableError(f"moving time {moving_time} s must be in (0, {MAX_PROFILE_MS / 1000}] s.")
        if not 0 <= accel_time <= moving_time / 2:
            raise UnreachableError(f"accel time {accel_time} s must be between 0 and half the moving time.")
        for joint, angle, low, high in zip(JOINT_NAMES, q, JOINT_LOWER, JOINT_UPPER, strict=True):
            if not low <= angle <= high:
                raise UnreachableError(
                    f"{joint} target {angle:.3f} rad is outside its limits [{low:.3f}, {high:.3f}] rad; "
                    f"nothing was moved."
                )
        collision = self_collision(q)
        if collision:
            raise UnreachableError(f"the goal is refused: {collision}; nothing was moved.")
        travel = np.abs(q - self.measured_positions())
        for joint, distance, limit in zip(JOINT_NAMES, travel, VELOCITY_LIMIT, strict=True):
            if distance / moving_time > limit:
                raise UnreachableError(
                    f"{joint} would move {distance:.3f} rad in {moving_time:.2f} s = "
                    f"{distance / moving_time:.2f} rad/s, above its {limit:.2f} rad/s limit; use a moving time "
                    f"of at least {distance / limit:.2f} s. Nothing was moved."
                )
        return q

    def set_positions(
        self, q, moving_time: float = DEFAULT_MOVING_TIME, accel_time: float = DEFAULT_ACCEL_TIME
    ) -> None:
        """Move the 5 arm joints to ``q`` (rad) in ``moving_time`` s with ``accel_time`` s ramps.

        Checked first (``check_command``, servo errors, torque); a refused command writes nothing. Profile
        registers are written only when the times change; the goals go out in one Sync Write.
        """
        with self._command_lock:
            self._check_ready()
            q = self.check_command(q, moving_time, accel_time)
            profile = _profile_ms(moving_time, accel_time)
            if profile != self._profile:
                self._write_profiles(*profile)
            goals = {sid: radians_to_position(a, *POSITION_LIMITS[sid]) for sid, a in zip(ARM_IDS, q, strict=True)}
            self.bus.sync_write("Goal_Position", goals)

    def torque_off(self) -> None:
        """Torque off on every servo: the arm goes limp and can be moved by hand (support it first)."""
        with self._command_lock:
            self._check_link()
            self._torque_on = False
            self._gripper = None
            for sid in ALL_IDS:
                self.bus.write(sid, "Torque_Enable", 0, ignore_alert=True)

    @property
    def estop_count(self) -> int:
        """How many e-stops there have been (pass it to ``torque_on`` when asking for it to run later)."""
        return self._estops

    def torque_on(self, estops_seen: int | None = None) -> None:
        """Torque on where the arm is now (goals = present positions), ending an e-stop; refused when ``estops_seen``
        (``estop_count`` when it was asked for) is given and an e-stop has come since."""
        with self._command_lock:
            self._check_link()
            self._enable_torque(end_estop=True, estops_seen=estops_seen)

    def estop(self, *, wait: bool = True) -> None:
        """E-stop: torque off on every servo now; commands are refused until ``torque_on``. Never raises.

        The arm is e-stopped from the first line. One Sync Write of Torque Enable = 0, ahead of routine bus
        traffic, reaches every servo that listens: sent from the calling thread, or with ``wait=False`` from the
        driver's e-stop thread, so that the caller never waits for the bus. The e-stop thread then writes it to
        each servo at once, and the state thread again until each has confirmed, after a reconnect too;
        ``estop_status`` says which have.
        """
        with self._estop_lock:
            self._estop = EStopProgress()
            self._estops += 1
            self._torque_on = False
            self._gripper = None
        if wait or self._estop_thread is None:
            self._broadcast_torque_off(ALL_IDS)
        self._estop_wanted.set()

    def _run_estops(self) -> None:
        """The e-stop thread: for every ``estop``, the broadcast (again, if the caller sent it: a Sync Write
        costs well under a millisecond) and at once each servo's confirming write, ahead of the state thread's
        next cycle (``_confirm_estop``)."""
        while True:
            self._estop_wanted.wait()
            if self._stop.is_set():
                return
            self._estop_wanted.clear()
            self._confirm_estop()

    def _broadcast_torque_off(self, ids) -> None:
        """One Sync Write of Torque Enable = 0 to ``ids`` ahead of routine traffic (servos do not confirm it);
        if it cannot go out, the state thread's retries still reach every servo."""
        try:
            self.bus.sync_write("Torque_Enable", {sid: 0 for sid in ids}, urgent=True)
        except ServoError as exc:
            log.warning("e-stop broadcast not sent (%s); torque off is retried servo by servo", exc)

    def _confirm_estop(self) -> None:
        """Torque Enable = 0 (again) to every e-stopped servo that has not confirmed it, as one Sync Write to them
        all and then a direct write to each, whose status packet is the confirmation (the e-stop thread once per
        e-stop, the state thread every cycle until none is left)."""
        progress = self._estop
        if progress is None or not progress.pending or self.bus.lost:
            return
        with self._torque_lock:
            if self._estop is None:
                return
            self._broadcast_torque_off(progress.pending)
        for sid in progress.pending:
            with self._torque_lock:
                if self._estop is None:
                    return
                try:
                    self.bus.write(sid, "Torque_Enable", 0, ignore_alert=True, retries=0, urgent=True)
                except PortLostError:
                    return
                except ServoError as exc:
                    self._note_torque_off(sid, exc)
                    continue
                self._note_torque_off(sid)

    def _note_torque_off(self, sid: int, failure: ServoError | None = None) -> None:
        """Record servo ``sid``'s answer to an e-stop's torque off: confirmed, or ``failure``."""
        with self._estop_lock:
            progress = self._estop
            if progress is None:
                return
            late = sid in progress.unanswered
            if failure is None:
                self._estop = replace(progress, confirmed=progress.confirmed | {sid})
            elif not late:
                self._estop = replace(progress, unanswered=progress.unanswered | {sid})
        if failure is None and late:
            log.info("e-stop: %s confirmed torque off at last", self.bus.label(sid))
        elif failure is not None and not late:
            log.warning("e-stop: %s did not confirm torque off (%s); retrying until it does", self.bus.label(sid),
                        failure)

    def reboot_servos(self, ids=None) -> list[int]:
        """Reboot servos in error (or ``ids``), then restore every RAM setting; returns the IDs rebooted.

        The shoulder and its shadow are rebooted together. Operating modes survive (EEPROM); profiles,
        the gripper's PWM and torque are written again.
        """
        with self._command_lock:
            self._check_link()
            if ids is None:
                ids = [sid for sid in ALL_IDS if self._read_error(sid)]
            ids = sorted(set(ids) | ({MASTER_ID, SHADOW_ID} if {MASTER_ID, SHADOW_ID} & set(ids) else set()))
            if ids:
                self._reboot(ids)
                self._restore_ram()
            return ids

    def _read_error(self, sid: int) -> int:
        try:
            bits = self.bus.read(sid, "Hardware_Error_Status", ignore_alert=True)
        except PortLostError:
            raise
        except ServoError:
            return -1
        self._hardware_errors = {**self._hardware_errors, sid: bits}
        return bits

    def _reboot(self, ids) -> None:
        self._error_epoch += 1
        for sid in ids:
            self.bus.reboot(sid)
        for sid in ids:
            deadline = self.clock.now() + REBOOT_TIMEOUT
            while True:
                try:
                    self.servos[sid] = self.bus.ping(sid, retries=0)
                    break
                except PortLostError:
                    raise
                except ServoError:
                    if self.clock.now() > deadline:
                        raise
                    self.clock.sleep(0.05)
            bits = self.bus.read(sid, "Hardware_Error_Status", ignore_alert=True)
            self._hardware_errors = {**self._hardware_errors, sid: bits}
            self._error_epoch += 1
            if bits:
                raise self.bus.hardware_error(sid, bits, "still in error after reboot")

    def reconnect(self) -> None:
        """Reopen a lost port, check every servo answers, and restore the RAM settings: torque as before, but
        during an e-stop it stays off and is sent again first. The state thread does this by itself every
        ``RECONNECT_PERIOD`` s once the port is lost; raises (ServoError) while it cannot."""
        with self._command_lock:
            self._reopen()

    def _reopen(self) -> None:
        """``reconnect`` with the command lock held."""
        self.bus.reconnect()
        if self.estopped:
            self._broadcast_torque_off(ALL_IDS)
        for sid in ALL_IDS:
            self.servos[sid] = self.bus.ping(sid)
        if self._torque_on:
            self._restore_ram()
        self._reconnection = None
        self._counters.consecutive = 0
        self._counters.missing = []

    # --- gripper --------------------------------------------------------------------------------------------

    @property
    def gripper_opening_mm(self) -> float | None:
        """Distance between the finger pads (mm) in the latest state."""
        return self._state.gripper_opening_mm if self._state else None

    @property
    def gripper_status(self) -> str:
        """'idle', 'opening', 'closing', 'open', 'closed' (at a finger limit), 'holding' (stalled on something)
        or 'blocked' (stalled while opening)."""
        return self._gripper_status

    def grasp_confirmed(self, min_mm: float, max_mm: float) -> bool:
        """True when the gripper stalled on an object and its opening is within [min_mm, max_mm]."""
        opening = self.gripper_opening_mm
        return self._gripper_status == "holding" and opening is not None and min_mm <= opening <= max_mm

    def gripper_open(self, pressure: float = 0.5) -> None:
        """Open with PWM 150 + pressure·200 (pressure 0…1); stops by itself fully open or on a stall."""
        self._gripper_command(+1, pressure)

    def gripper_close(self, pressure: float = 0.5) -> None:
        """Close with PWM −(150 + pressure·200); stops fully closed, or (PWM 0) when it stalls on a block."""
        self._gripper_command(-1, pressure)

    def _gripper_command(self, direction: int, pressure: float) -> None:
        if not 0.0 <= pressure <= 1.0:
            raise ValueError(f"gripper pressure must be between 0 and 1, got {pressure}")
        with self._command_lock:
            self._check_ready()
            opening = self.gripper_opening_mm
            if opening is not None and self._at_limit(direction, opening):
                self._gripper_status = "open" if direction > 0 else "closed"
                return
            pwm = GRIPPER_PWM_LOWER + pressure * (GRIPPER_PWM_UPPER - GRIPPER_PWM_LOWER)
            with self._gripper_lock:
                self.bus.write(GRIPPER_ID, "Goal_PWM", direction * int(round(pwm)))
                self._gripper = _GripperMotion(direction, self.clock.now())
                self._gripper_status = "opening" if direction > 0 else "closing"

    @staticmethod
    def _at_limit(direction: int, opening: float) -> bool:
        if direction > 0:
            return opening >= MAX_OPENING - GRIPPER_LIMIT_MARGIN_MM
        return opening <= MIN_OPENING + GRIPPER_LIMIT_MARGIN_MM

    def _gripper_step(self, state: JointState) -> None:
        """Stop the gripper's PWM at a finger limit or when it has stood still short of one (a stall)."""
        motion = self._gripper
        if motion is None:
            return
        now = state.timestamp
        if self._at_limit(motion.direction, state.gripper_opening_mm):
            outcome = "open" if motion.direction > 0 else "closed"
        elif now - motion.started < GRIPPER_START_GRACE or abs(state.gripper_velocity) > GRIPPER_STALL_SPEED:
            motion.still_since = None
            return
        elif motion.still_since is None:
            motion.still_since = now
            return
        elif now - motion.still_since < GRIPPER_STALL_TIME:
            return
        else:
            outcome = "blocked" if motion.direction > 0 else "holding"
        with self._gripper_lock:
            if self._gripper is motion:  # not replaced by a new command meanwhile
                self.bus.write(GRIPPER_ID, "Goal_PWM", 0)
                self._gripper = None
                self._gripper_status = outcome
