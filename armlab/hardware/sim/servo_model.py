"""One virtual Dynamixel X-series servo (XM430-W350 or XL430-W250): control table, write rules and motion.

Frames. The *shaft* position is the physical motor angle in counts in the un-reversed motor frame (what Present
Position reads with Drive Mode 0 and Homing Offset 0). The *register* frame is what Present/Goal Position use:
``present = R(shaft + Homing_Offset)`` with ``R(x) = x`` normally and ``R(x) = 4096 − x`` when Drive Mode bit 0
(reverse) is set, so 2048 stays 2048 and the joint angle (present − 2048)·2π/4096 simply changes sign. The
Homing Offset is applied before the reversal (e-manual: its sign is not reversed in reverse mode), which is
what makes the Interbotix shadow calibration HO = shadow − master come out right. Velocities, PWM, current and
load are all in the register frame too: positive Goal PWM always increases Present Position.

Physics is integrated lazily from the injected clock whenever the servo is read, written or asked for its
angle; nothing runs between packets. Position modes follow the Dynamixel trapezoid (``profile``); PWM and
current modes move at a speed proportional to the goal (clamped by the position limits); with torque off the
shaft only moves by hand. Effort (Present Current on the XM, Present Load on the XL) is a gravity-like constant
plus a term proportional to acceleration, and rises when the servo pushes against an obstruction.

Deliberate simplifications: baud rate, Return Delay Time, Bus Watchdog, multi-turn wrapping and indirect
addresses are not modelled (reads past address 146 are access errors); a write is all-or-nothing; writing
Operating Mode resets its dependants on every write, even with the same value; Velocity Limit caps
velocity-based profiles but not time-based ones; an out-of-range Goal Position in position mode is a data limit
error (0x06); enabling torque while a Shutdown error is latched is refused with an access error (0x07).
"""

from __future__ import annotations

import math
import threading

from armlab.clock import Clock, WallClock
from armlab.errors import HardwareError
from armlab.hardware.control_table import (
    ALERT_BIT,
    EEPROM_END,
    OPERATING_MODES,
    POSITION_CENTRE,
    POSITION_RAD_PER_COUNT,
    XL430_W250,
    XM430_W350,
    load_register_name,
    position_counts,
    position_to_radians,
    table_for,
    to_signed,
    to_unsigned,
)
from armlab.hardware.sim.profile import STEP, Profile, time_based, velocity_based

INSTRUCTION_ERROR = 0x02
CRC_ERROR = 0x03
DATA_RANGE_ERROR = 0x04
DATA_LENGTH_ERROR = 0x05
DATA_LIMIT_ERROR = 0x06
ACCESS_ERROR = 0x07

CURRENT_MODE, VELOCITY_MODE, POSITION_MODE, EXTENDED_POSITION_MODE, CURRENT_POSITION_MODE, PWM_MODE = (
    0, 1, 3, 4, 5, 16)
POSITION_MODES = (POSITION_MODE, EXTENDED_POSITION_MODE, CURRENT_POSITION_MODE)

COUNTS_PER_TURN = round(2.0 * math.pi / POSITION_RAD_PER_COUNT)
"""Position counts in one turn of the shaft."""
COUNTS_S_PER_VELOCITY_UNIT = 0.229 * COUNTS_PER_TURN / 60.0
"""Present/Goal Velocity and velocity-based Profile Velocity unit (0.229 rpm) in counts/s."""
COUNTS_S2_PER_ACCEL_UNIT = 214.577 * COUNTS_PER_TURN / 3600.0
"""Velocity-based Profile Acceleration unit (214.577 rev/min²) in counts/s²."""
FULL_PWM = 885
FULL_PWM_SPEED = 57.0 * COUNTS_PER_TURN / 60.0
"""No-load speed at 100 % PWM (counts/s), about 57 rpm."""
FULL_EFFORT_ACCEL = 20000.0
"""Acceleration (counts/s², about 30 rad/s²) that would take the whole torque."""
HOLD_EFFORT = 0.03
"""Effort fraction needed to hold the arm against gravity-like loads."""
FREE_PWM_EFFORT = 0.15
"""Fraction of the PWM duty that shows as load when nothing blocks the motion."""
STALL_EFFORT_PER_COUNT = 1.0 / 200.0
"""Effort fraction per count of position error (at the default P gain) when an obstruction blocks a move."""
AMBIENT_C = 30.0
HEAT_C_AT_FULL_EFFORT = 40.0
THERMAL_TIME_CONSTANT_S = 300.0
IN_POSITION_COUNTS = 2.0
TABLE_END = 147
"""First address past the modelled control table."""

_STATIC_RANGES = {
    "ID": (0, 252), "Baud_Rate": (0, 7), "Return_Delay_Time": (0, 254), "Secondary_ID": (0, 255),
    "Protocol_Type": (1, 2), "Homing_Offset": (-1044479, 1044479), "Moving_Threshold": (0, 1023),
    "Temperature_Limit": (0, 100), "PWM_Limit": (0, 885), "Current_Limit": (0, 1193),
    "Velocity_Limit": (0, 1023), "Max_Position_Limit": (0, 4095), "Min_Position_Limit": (0, 4095),
    "Startup_Configuration": (0, 3), "Torque_Enable": (0, 1), "LED": (0, 1), "Status_Return_Level": (0, 2),
    "Bus_Watchdog": (0, 127), "Profile_Acceleration": (0, 32767), "Profile_Velocity": (0, 32767),
}
_VOLTAGE_RANGES = {XM430_W350: (95, 160), XL430_W250: (60, 140)}
_GOAL_LIMITS = {"Goal_PWM": "PWM_Limit", "Goal_Current": "Current_Limit", "Goal_Velocity": "Velocity_Limit"}
_DRIVE_MODE_BITS = 0x0D
_GAIN_MAX = 16383


class VirtualServo:
    """A virtual X-series servo.

    ``shaft_position`` is the initial motor angle in counts (un-reversed frame, see the module docstring);
    ``name`` is the joint name used in messages. Public methods are thread-safe; the chain calls the bus-side
    methods (``read``, ``write``, …) from its I/O thread.
    """

    def __init__(self, servo_id: int, model: int, *, shaft_position: float = float(POSITION_CENTRE), name: str = ""):
        self._model = model
        try:
            self._table = table_for(model)
        except KeyError as exc:
            raise HardwareError(f"virtual servo {servo_id} ({name}): {exc.args[0]}") from None
        self.name = name
        self._lock = threading.RLock()
        self._clock: Clock = WallClock()
        self._memory = bytearray(TABLE_END)
        self._shaft = float(shaft_position)
        self._velocity = 0.0
        self._effort = 0.0
        self._stalled = False
        self._temperature = AMBIENT_C
        self._profile = Profile(0.0, 0.0, [], STEP)
        self._stall_present: float | None = None
        self._travel: tuple[float, float] | None = None
        self._coupled: list[tuple[VirtualServo, float]] = []
        self._registered: tuple[int, bytes] | None = None
        self._responsive = True
        self._t = self._clock.now()
        self._factory_defaults(keep_id=False, keep_baud=False)
        self._set("ID", servo_id)

    # ----- public API ---------------------------------------------------------------------------------------

    @property
    def id(self) -> int:
        """The servo's present ID (register 7)."""
        with self._lock:
            return self._get("ID")

    @property
    def model(self) -> int:
        """Model number (1020 XM430-W350, 1060 XL430-W250)."""
        return self._model

    @property
    def responsive(self) -> bool:
        """False while the servo ignores the bus (see ``set_responsive``)."""
        return self._responsive

    def joint_angle(self) -> float:
        """Angle in rad a reader of Present Position computes: (present − 2048)·2π/4096, in this servo's frame."""
        with self._lock:
            self._update()
            return position_to_radians(self._to_present(self._shaft))

    def move_by_hand(self, angle_rad: float) -> None:
        """Turn the shaft by hand so that ``joint_angle()`` reads ``angle_rad``; only while torque is off.

        Mechanically coupled servos (the RX200 shoulder and its shadow) turn with it.
        """
        with self._lock:
            self._update()
            for servo in [self] + [other for other, _ in self._coupled]:
                if servo._get("Torque_Enable"):
                    raise HardwareError(
                        f"servo {servo._label()} has torque on and cannot be moved by hand; "
                        "write Torque_Enable = 0 first")
            self._shaft = self._to_shaft(position_counts(angle_rad))
            for other, total in self._coupled:
                with other._lock:
                    other._update()
                    other._shaft = total - self._shaft

    def set_stall_limit(self, lower_angle_rad: float | None) -> None:
        """Put an obstruction at ``lower_angle_rad`` (joint_angle frame): the servo cannot go below it.

        Pushing against it stops the motion and raises Present Load/Current. None removes the obstruction.
        """
        with self._lock:
            self._update()
            self._stall_present = (
                None if lower_angle_rad is None else position_counts(lower_angle_rad))

    def set_travel(self, lower_angle_rad: float, upper_angle_rad: float) -> None:
        """Mechanical end stops (joint_angle frame, rad) of what the servo drives, e.g. the gripper fingers'
        rails: the servo cannot turn beyond them, whatever its goal or position limits."""
        with self._lock:
            self._travel = (position_counts(lower_angle_rad), position_counts(upper_angle_rad))

    def inject_hardware_error(self, bits: int) -> None:
        """Latch Hardware Error Status bits (e.g. 0x20 overload) until reboot; status packets carry Alert.

        Bits that are also set in Shutdown (63) switch the torque off, and torque stays off until a reboot.
        """
        with self._lock:
            self._update()
            self._set("Hardware_Error_Status", self._get("Hardware_Error_Status") | bits)
            if bits & self._get("Shutdown"):
                self._set_torque(False)

    def set_responsive(self, responsive: bool) -> None:
        """False makes the servo ignore every packet, as if its cable were pulled; its state is kept."""
        self._responsive = bool(responsive)

    # ----- bus side (called by the chain) -------------------------------------------------------------------

    def attach_clock(self, clock: Clock) -> None:
        """Use ``clock`` for physics time from now on (the chain calls this with its own clock)."""
        with self._lock:
            self._update()
            self._clock = clock
            self._t = clock.now()

    @property
    def secondary_id(self) -> int:
        """Secondary (shadow) ID; 253-255 mean none."""
        with self._lock:
            return self._get("Secondary_ID")

    @property
    def status_return_level(self) -> int:
        """0: reply to ping only; 1: ping and reads; 2: everything."""
        with self._lock:
            return self._get("Status_Return_Level")

    def error_byte(self, error: int = 0) -> int:
        """Status error byte: ``error`` number plus the Alert bit while a hardware error is latched."""
        with self._lock:
            return error | (ALERT_BIT if self._get("Hardware_Error_Status") else 0)

    def ping_params(self) -> bytes:
        """Ping reply parameters: model number (little-endian) and firmware version."""
        with self._lock:
            return bytes(self._memory[0:2]) + bytes(self._memory[6:7])

    def read(self, address: int, length: int) -> tuple[int, bytes]:
        """(error number, ``length`` bytes from ``address``); out-of-table reads give an access error and zeros."""
        with self._lock:
            if address < 0 or length < 0 or address + length > TABLE_END:
                return ACCESS_ERROR, bytes(length)
            self._update()
            self._publish()
            return 0, bytes(self._memory[address:address + length])

    def write(self, address: int, data: bytes, *, via_secondary: bool = False) -> int:
        """Write ``data`` at ``address`` with the firmware's checks; returns the error number (0 = done).

        ``via_secondary`` marks a packet addressed to the Secondary ID: only RAM may be written that way.
        """
        with self._lock:
            self._update()
            values, error = self._check_write(address, bytes(data), via_secondary)
            if error:
                return error
            for name, value in values:
                self._apply(name, value)
            return 0

    def reg_write(self, address: int, data: bytes, *, via_secondary: bool = False) -> int:
        """Check and hold a write until ``action``; returns the error number."""
        with self._lock:
            self._update()
            _, error = self._check_write(address, bytes(data), via_secondary)
            if not error:
                self._registered = (address, bytes(data))
                self._set("Registered_Instruction", 1)
            return error

    def action(self) -> int:
        """Carry out the registered write; instruction error if there is none."""
        with self._lock:
            if self._registered is None:
                return INSTRUCTION_ERROR
            address, data = self._registered
            self._registered = None
            self._set("Registered_Instruction", 0)
            return self.write(address, data)

    def reboot(self) -> None:
        """RAM back to defaults: torque off, profiles 0, goals reset, hardware error cleared. EEPROM stays."""
        with self._lock:
            self._update()
            self._ram_defaults()

    def factory_reset(self, option: int) -> int:
        """Factory Reset: 0xFF everything, 0x01 all but the ID, 0x02 all but ID and baud; error number."""
        if option not in (0x01, 0x02, 0xFF):
            return DATA_RANGE_ERROR
        with self._lock:
            self._update()
            self._factory_defaults(keep_id=option != 0xFF, keep_baud=option == 0x02)
            return 0

    # ----- registers ----------------------------------------------------------------------------------------

    def _label(self) -> str:
        return f"{self._get('ID')} ({self.name})" if self.name else str(self._get("ID"))

    def _get(self, name: str) -> int:
        reg = self._table[name]
        value = int.from_bytes(self._memory[reg.address:reg.address + reg.size], "little")
        return to_signed(value, reg.size) if reg.signed else value

    def _set(self, name: str, value: int) -> None:
        reg = self._table[name]
        self._memory[reg.address:reg.address + reg.size] = to_unsigned(int(value), reg.size).to_bytes(
            reg.size, "little")

    def _factory_defaults(self, keep_id: bool, keep_baud: bool) -> None:
        kept = {name: self._get(name) for name, keep in (("ID", keep_id), ("Baud_Rate", keep_baud)) if keep}
        for reg in self._table.values():
            if reg.address < EEPROM_END:
                self._set(reg.name, reg.default or 0)
        for name, value in kept.items():
            self._set(name, value)
        self._ram_defaults()

    def _ram_defaults(self) -> None:
        for reg in self._table.values():
            if reg.address >= EEPROM_END:
                self._set(reg.name, reg.default or 0)
        self._reset_goal_limits()
        self._set_torque(False)
        self._registered = None
        self._set("Goal_Position", round(self._to_present(self._shaft)))

    def _reset_goal_limits(self) -> None:
        self._set("Goal_PWM", self._get("PWM_Limit"))
        if "Goal_Current" in self._table:
            self._set("Goal_Current", self._get("Current_Limit"))

    def _check_write(self, address: int, data: bytes, via_secondary: bool) -> tuple[list[tuple[str, int]], int]:
        """The (name, value) pairs a write sets, in address order, or the error number that refuses it."""
        end = address + len(data)
        regs = [r for r in self._table.values() if r.address < end and r.address + r.size > address]
        if not data or not regs:
            return [], ACCESS_ERROR
        values = []
        for reg in sorted(regs, key=lambda r: r.address):
            if reg.address < address or reg.address + reg.size > end:
                return [], DATA_LENGTH_ERROR
            if not reg.writable:
                return [], ACCESS_ERROR
            if reg.eeprom and (via_secondary or self._get("Torque_Enable")):
                return [], ACCESS_ERROR
            raw = int.from_bytes(data[reg.address - address:reg.address - address + reg.size], "little")
            values.append((reg.name, to_signed(raw, reg.size) if reg.signed else raw))
        for name, value in values:
            error = self._value_error(name, value)
            if error:
                return [], error
        return values, 0

    def _value_error(self, name: str, value: int) -> int:
        """Error number for writing ``value`` to register ``name`` in the present state, 0 if allowed."""
        if name in _STATIC_RANGES:
            low, high = _STATIC_RANGES[name]
        elif name in ("Max_Voltage_Limit", "Min_Voltage_Limit"):
            low, high = _VOLTAGE_RANGES[self._model]
        elif name.endswith("_Gain"):
            low, high = 0, _GAIN_MAX
        elif name == "Operating_Mode":
            return 0 if value in OPERATING_MODES[self._model] else DATA_RANGE_ERROR
        elif name == "Drive_Mode":
            return DATA_RANGE_ERROR if value & ~_DRIVE_MODE_BITS else 0
        elif name in _GOAL_LIMITS:
            return DATA_LIMIT_ERROR if abs(value) > self._get(_GOAL_LIMITS[name]) else 0
        elif name == "Goal_Position":
            if self._get("Operating_Mode") == POSITION_MODE:
                inside = self._get("Min_Position_Limit") <= value <= self._get("Max_Position_Limit")
                return 0 if inside else DATA_LIMIT_ERROR
            return 0 if abs(value) <= 1048575 else DATA_RANGE_ERROR
        else:
            return 0
        if not low <= value <= high:
            return DATA_RANGE_ERROR
        if name == "Torque_Enable" and value and self._get("Hardware_Error_Status") & self._get("Shutdown"):
            return ACCESS_ERROR
        return 0

    def _apply(self, name: str, value: int) -> None:
        """Store a checked value and carry out its side effects."""
        if name == "Torque_Enable":
            self._set_torque(bool(value))
            return
        self._set(name, value)
        if name == "Operating_Mode":
            for reg in self._table.values():
                if reg.name.endswith("_Gain"):
                    self._set(reg.name, reg.default or 0)
            self._set("Profile_Velocity", 0)
            self._set("Profile_Acceleration", 0)
            self._reset_goal_limits()
        elif name == "Goal_Position" and self._get("Torque_Enable") and self._mode() in POSITION_MODES:
            self._plan(float(value))

    def _set_torque(self, on: bool) -> None:
        self._set("Torque_Enable", int(on))
        self._velocity = 0.0
        present = self._to_present(self._shaft)
        self._profile = Profile(self._t, present, [], STEP)
        if on:
            self._set("Goal_Position", round(present))

    # ----- motion -------------------------------------------------------------------------------------------

    def _mode(self) -> int:
        return self._get("Operating_Mode")

    def _reversed(self) -> bool:
        return bool(self._get("Drive_Mode") & 0x01)

    def _to_present(self, shaft: float) -> float:
        x = shaft + self._get("Homing_Offset")
        return COUNTS_PER_TURN - x if self._reversed() else x

    def _to_shaft(self, present: float) -> float:
        x = COUNTS_PER_TURN - present if self._reversed() else present
        return x - self._get("Homing_Offset")

    def _plan(self, goal: float) -> None:
        """Start a profile from the present state to ``goal`` (register-frame counts)."""
        x0, v0 = self._to_present(self._shaft), self._velocity
        pv, pa = self._get("Profile_Velocity"), self._get("Profile_Acceleration")
        vlimit = max(self._get("Velocity_Limit"), 1) * COUNTS_S_PER_VELOCITY_UNIT
        if pv == 0:
            self._profile = velocity_based(self._t, x0, v0, goal, vlimit, math.inf)
        elif self._get("Drive_Mode") & 0x04:
            self._profile = time_based(self._t, x0, v0, goal, pv / 1000.0, pa / 1000.0)
        else:
            vmax = min(pv * COUNTS_S_PER_VELOCITY_UNIT, vlimit)
            amax = pa * COUNTS_S2_PER_ACCEL_UNIT if pa else math.inf
            self._profile = velocity_based(self._t, x0, v0, goal, vmax, amax)

    def _clamp(self, present: float, with_limits: bool) -> tuple[float, str]:
        """``present`` kept above the obstruction (and inside the position limits): (value, what stopped it)."""
        if with_limits:
            low, high = self._get("Min_Position_Limit"), self._get("Max_Position_Limit")
            if present < low:
                present, hit = float(low), "limit"
            elif present > high:
                present, hit = float(high), "limit"
            else:
                hit = ""
        else:
            hit = ""
        if self._stall_present is not None and present < self._stall_present:
            return self._stall_present, "obstacle"
        if self._travel is not None and not self._travel[0] <= present <= self._travel[1]:
            return min(max(present, self._travel[0]), self._travel[1]), "obstacle"
        return present, hit

    def _update(self) -> None:
        """Integrate the motion from the last update to the clock's present time."""
        now = max(self._clock.now(), self._t)
        dt, self._t = now - self._t, now
        mode = self._mode()
        present = self._to_present(self._shaft)
        if dt <= 0.0 and mode not in POSITION_MODES and self._get("Torque_Enable"):
            return  # no time has passed: a driven motion is as the last update left it
        effort, self._stalled = 0.0, False
        if not self._get("Torque_Enable"):
            self._velocity = 0.0
        elif mode in POSITION_MODES:
            x, v, a = self._profile.state(now)
            present, hit = self._clamp(x, with_limits=False)
            self._stalled = bool(hit)
            self._velocity = 0.0 if hit else v
            effort = (x - present) * STALL_EFFORT_PER_COUNT if hit else HOLD_EFFORT + a / FULL_EFFORT_ACCEL
        elif mode == VELOCITY_MODE:
            present, effort = self._integrate_velocity(present, dt)
        else:
            duty = self._drive_duty()
            present, hit = self._clamp(present + duty * FULL_PWM_SPEED * dt, with_limits=True)
            self._velocity = 0.0 if hit else duty * FULL_PWM_SPEED
            self._stalled = hit == "obstacle"
            effort = duty if self._stalled else (0.0 if hit else duty * FREE_PWM_EFFORT)
        self._shaft = self._to_shaft(present)
        self._effort = max(-1.0, min(1.0, effort))
        heat = AMBIENT_C + HEAT_C_AT_FULL_EFFORT * abs(self._effort)
        self._temperature += (heat - self._temperature) * (1.0 - math.exp(-dt / THERMAL_TIME_CONSTANT_S))

    def _integrate_velocity(self, present: float, dt: float) -> tuple[float, float]:
        """Velocity mode: ramp toward Goal Velocity at Profile Acceleration (0 = at once); (present, effort)."""
        target = self._get("Goal_Velocity") * COUNTS_S_PER_VELOCITY_UNIT
        accel = self._get("Profile_Acceleration") * COUNTS_S2_PER_ACCEL_UNIT
        v0 = self._velocity
        ramp = abs(target - v0) / accel if accel else 0.0
        a = math.copysign(accel, target - v0)
        if dt < ramp:
            self._velocity = v0 + a * dt
            return present + v0 * dt + 0.5 * a * dt * dt, HOLD_EFFORT + a / FULL_EFFORT_ACCEL
        self._velocity = target
        return present + v0 * ramp + 0.5 * a * ramp * ramp + target * (dt - ramp), HOLD_EFFORT

    def _drive_duty(self) -> float:
        """Signed duty fraction in PWM mode (Goal PWM / 885) or current mode (Goal Current / 1193)."""
        if self._mode() == PWM_MODE:
            return self._get("Goal_PWM") / FULL_PWM
        return self._get("Goal_Current") / self._table["Current_Limit"].default

    def _publish(self) -> None:
        """Write the present-state registers from the integrated motion."""
        now = self._t
        present = self._to_present(self._shaft)
        torque = self._get("Torque_Enable")
        positional = bool(torque) and self._mode() in POSITION_MODES
        ongoing = positional and now < self._profile.end
        velocity_units = round(self._velocity / COUNTS_S_PER_VELOCITY_UNIT)
        self._set("Present_Position", round(present))
        self._set("Present_Velocity", velocity_units)
        if self._model == XM430_W350:
            self._set(load_register_name(self._model), round(self._effort * self._get("Current_Limit")))
        else:
            self._set(load_register_name(self._model), round(self._effort * 1000))
        self._set("Present_PWM", self._get("Goal_PWM") if torque and self._mode() == PWM_MODE
                  else round(self._effort * FULL_PWM))
        moving = ongoing or abs(velocity_units) > self._get("Moving_Threshold")
        self._set("Moving", int(moving))
        status = 0
        if positional:
            x, v, _ = self._profile.state(now)
            self._set("Position_Trajectory", round(x))
            self._set("Velocity_Trajectory", round(v / COUNTS_S_PER_VELOCITY_UNIT))
            at_goal = abs(self._get("Goal_Position") - present) <= IN_POSITION_COUNTS
            status = (0x01 if at_goal and not ongoing else 0) | (0x02 if ongoing else 0)
            status |= (0x08 if self._stalled else 0) | self._profile.kind
        self._set("Moving_Status", status)
        self._set("Realtime_Tick", int(now * 1000.0) % 32768)
        self._set("Present_Input_Voltage", 120 - round(3 * abs(self._effort)))
        self._set("Present_Temperature", round(self._temperature))


def couple_mirrored(a: VirtualServo, b: VirtualServo, total_counts: float) -> None:
    """Mount ``a`` and ``b`` on one joint facing each other: their shafts always sum to ``total_counts``
    when moved by hand (the RX200 shoulder and shoulder_shadow)."""
    b._lock = a._lock  # one lock for the pair, so hand moves from two threads cannot deadlock
    a._coupled.append((b, total_counts))
    b._coupled.append((a, total_counts))

