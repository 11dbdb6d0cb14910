"""The RX200 driver: Interbotix V2 start-up, checked position commands, joint state at 100 Hz, gripper, e-stop.

Servos (Interbotix ``rx200.yaml``): 1 waist, 2 shoulder, 3 shoulder shadow (Secondary ID 2, reversed),
4 elbow, 5 wrist_angle, 6 wrist_rotate, 7 gripper. Angles are in each joint's frame (rad, 0 = home, the
reversal of elbow and wrist_angle is done by the servos' Drive Mode), velocities rad/s, gripper opening mm.

Start-up follows the Interbotix driver: ping, torque off, EEPROM values in YAML order, shadow homing offset,
operating modes (arm: position with a time-based profile; gripper: PWM), profile registers after the mode,
torque on. Unlike Interbotix it writes Goal Position = Present Position and Goal PWM = 0 before any torque
on, so nothing moves; it reboots servos found in error at start-up, and restores every RAM setting after a
reboot or a reconnect.

A background thread sync-reads position, velocity and effort of IDs 1, 2, 4, 5, 6, 7 at ``state_rate_hz``
(clock time) and temperature, voltage and Hardware Error Status of every servo at ``health_rate_hz``. A failed
read is counted and publishes nothing, so the latest ``JointState`` is always a real measurement (check its
``timestamp``). The same thread stops the gripper's PWM at the finger limits or when it stalls.
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass, field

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

POSITION_MODE, PWM_MODE = 3, 16
REVERSE_BIT, TIME_PROFILE_BIT = 0x01, 0x04
HOMING_OFFSET_LIMIT = 1024
"""Position mode ignores a Homing Offset beyond ±1024 counts."""
DEFAULT_MOVING_TIME, DEFAULT_ACCEL_TIME = 2.0, 0.3
"""Interbotix defaults (s); as time-based profile registers Profile_Velocity 2000 ms, Profile_Acceleration 300 ms."""
MAX_PROFILE_MS = 32737
MOTION_START, MOTION_LENGTH = 126, 12
"""The Interbotix joint-state read: Present Current/Load, Velocity, Position (and 2 spare bytes)."""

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


class RX200:
    """The RX200 arm on a Dynamixel bus (a U2D2 port or the virtual chain's pty).

    ``start()`` runs the start-up sequence and the state thread; ``stop()`` ends them and closes the port.
    Commands may come from any thread; ``estop()`` overtakes routine bus traffic.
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
    ):
        self.clock = clock or WallClock()
        self.bus = DynamixelBus(port_name, names=SERVO_NAMES, retries=retries, latency_ms=latency_ms, clock=self.clock)
        self.state_period = 1.0 / state_rate_hz
        self.health_period = 1.0 / health_rate_hz
        self.servos: dict[int, PingInfo] = {}
        self._state: JointState | None = None
        self._health: tuple[ServoHealth, ...] = ()
        self._health_time: float | None = None
        self._hardware_errors: dict[int, int] = {}
        self._error_epoch = 0
        self._counters = _Counters()
        self._profile: tuple[int, int] | None = None
        self._torque_on = False
        self._estopped = False
        self._gripper: _GripperMotion | None = None
        self._gripper_status = "idle"
        self._command_lock = self.clock.lock()
        self._gripper_lock = self.clock.lock()
        """Held while deciding on and writing the gripper's PWM (commands and the state thread's stops)."""
        self._stop = threading.Event()
        self._thread = None

    # --- life cycle -----------------------------------------------------------------------------------------

    def start(self) -> RX200:
        """Open the port, configure every servo as Interbotix does (no motion), start the state thread."""
        self.bus.open()
        try:
            self._start_up()
        except BaseException:
            self.bus.close()
            raise
        self._stop.clear()
        self._thread = self.clock.thread(self._run, "rx200-state")
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop the state thread and close the port (servos keep their torque state)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        self.bus.close()

    def __enter__(self) -> RX200:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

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

    def _enable_torque(self) -> None:
        """Torque on without motion: goals set to the present positions and the gripper's PWM to 0 first."""
        bus = self.bus
        for sid in POSITION_IDS:
            bus.write(sid, "Goal_Position", bus.read(sid, "Present_Position"))
        bus.write(GRIPPER_ID, "Goal_PWM", 0)
        for sid in ALL_IDS:
            bus.write(sid, "Torque_Enable", 1)
        self._gripper = None
        self._gripper_status = "idle"
        self._torque_on = True
        self._estopped = False

    def _restore_ram(self) -> None:
        """Re-write every RAM setting a reboot or power loss resets: profiles, gripper PWM, torque."""
        self._write_profiles(*(self._profile or _profile_ms(DEFAULT_MOVING_TIME, DEFAULT_ACCEL_TIME)))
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
        return self._torque_on

    @property
    def status(self) -> str:
        """One line for the status bar: what is wrong and what to do, or 'ok'."""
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
        if self._estopped:
            return "e-stopped: torque is off; turn torque on to resume"
        if not self._torque_on:
            return "torque off: the arm can be moved by hand"
        return "ok"

    def _run(self) -> None:
        next_cycle = next_health = self.clock.now()
        while not self._stop.is_set():
            now = self.clock.now()
            if not self.bus.lost:
                self._cycle(now >= next_health)
                if now >= next_health:
                    next_health = now + self.health_period
            next_cycle += self.state_period
            delay = next_cycle - self.clock.now()
            if delay > 0:
                self.clock.sleep(delay)
            elif delay < -CATCH_UP_PERIODS * self.state_period:
                next_cycle = self.clock.now()  # too far behind: give up the missed slots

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
        data = self.bus.sync_read(STATE_IDS, MOTION_START, MOTION_LENGTH)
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
            power = self.bus.sync_read(ALL_IDS, 144, 3)
            errors = self.bus.sync_read(ALL_IDS, 70, 1)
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

    def _check_ready(self) -> None:
        """Refuse commands while the port is lost, a servo is in error, or torque is off."""
        self.bus.check_open()
        if self.hardware_errors:
            sid, bits = next(iter(self.hardware_errors.items()))
            raise self.bus.hardware_error(sid, bits, "command refused")
        if self._estopped:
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
        data = self.bus.sync_read(ARM_IDS, 132, 4)
        return np.array([position_to_radians(data[sid]["Present_Position"]) for sid in ARM_IDS])

    def check_command(self, q, moving_time: float, accel_time: float) -> np.ndarray:
        """Validate a joint command; returns it as an array or raises UnreachableError saying why.

        Every angle must lie within the joint limits, and |Δq| / moving_time (from the measured position)
        within each joint's speed limit. The accel time must be at most half the moving time.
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
            self.bus.sync_write(
                "Goal_Position", {sid: radians_to_position(a) for sid, a in zip(ARM_IDS, q, strict=True)}
            )

    def torque_off(self) -> None:
        """Torque off on every servo: the arm goes limp and can be moved by hand (support it first)."""
        with self._command_lock:
            self._torque_on = False
            self._gripper = None
            for sid in ALL_IDS:
                self.bus.write(sid, "Torque_Enable", 0, ignore_alert=True)

    def torque_on(self) -> None:
        """Torque on where the arm is now (goals = present positions), ending an e-stop."""
        with self._command_lock:
            self.bus.check_open()
            self._enable_torque()

    def estop(self) -> None:
        """Torque off on every servo now, ahead of any other bus traffic; commands are refused afterwards.

        One Sync Write reaches all servos at once; each then confirms with its own write. Raises ServoError
        listing servos that did not confirm (the Sync Write still reached them if the bus works).
        """
        self._estopped = True
        self._torque_on = False
        self._gripper = None
        failures = []
        with self.bus.urgent():
            self.bus.sync_write("Torque_Enable", {sid: 0 for sid in ALL_IDS}, urgent=True)
            for sid in ALL_IDS:
                try:
                    self.bus.write(sid, "Torque_Enable", 0, ignore_alert=True, retries=1, urgent=True)
                except ServoError as exc:
                    failures.append(str(exc))
        if failures:
            raise ServoError("e-stop: torque-off not confirmed by " + "; ".join(failures))

    def reboot_servos(self, ids=None) -> list[int]:
        """Reboot servos in error (or ``ids``), then restore every RAM setting; returns the IDs rebooted.

        The shoulder and its shadow are rebooted together. Operating modes survive (EEPROM); profiles,
        the gripper's PWM and torque are written again.
        """
        with self._command_lock:
            self.bus.check_open()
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
        """Reopen a lost port, check every servo answers, and restore the RAM settings (torque as before)."""
        with self._command_lock:
            torque = self._torque_on
            self.bus.reconnect()
            for sid in ALL_IDS:
                self.servos[sid] = self.bus.ping(sid)
            if torque:
                self._restore_ram()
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
