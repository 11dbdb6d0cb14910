"""Dynamixel X-series control tables as data (Protocol 2.0): XM430-W350 (model 1020) and XL430-W250 (1060).

Each register has an address, a size in bytes, whether it is signed, whether it lives in EEPROM (addresses
below 64, locked while torque is on), whether it is writable, its unit and the model's default value. Models
are told apart by the number a ping returns; nothing assumes a model from a servo ID.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

XM430_W350 = 1020
XL430_W250 = 1060
MODEL_NAMES = {XM430_W350: "XM430-W350", XL430_W250: "XL430-W250"}

EEPROM_END = 64
"""Addresses below this are EEPROM: writable only while Torque Enable is 0."""

POSITION_RAD_PER_COUNT = 2.0 * math.pi / 4096.0
POSITION_CENTRE = 2048
VELOCITY_RAD_S_PER_UNIT = 0.229 * 2.0 * math.pi / 60.0
CURRENT_MA_PER_UNIT = 2.69
LOAD_PERCENT_PER_UNIT = 0.1
PWM_PERCENT_PER_UNIT = 0.113
VOLTAGE_V_PER_UNIT = 0.1


@dataclass(frozen=True)
class Register:
    """One control-table item. ``default`` is None where the e-manual gives none."""

    name: str
    address: int
    size: int
    signed: bool = False
    writable: bool = True
    unit: str = ""
    default: int | None = 0

    @property
    def eeprom(self) -> bool:
        return self.address < EEPROM_END


def _common(xm: bool) -> list[Register]:
    """Registers shared by both models, with the given model's defaults."""

    def pick(xm_value: int, xl_value: int) -> int:
        return xm_value if xm else xl_value

    return [
        Register("Model_Number", 0, 2, writable=False, default=XM430_W350 if xm else XL430_W250),
        Register("Model_Information", 2, 4, writable=False),
        Register("Firmware_Version", 6, 1, writable=False, default=45),
        Register("ID", 7, 1, default=1),
        Register("Baud_Rate", 8, 1, default=1),
        Register("Return_Delay_Time", 9, 1, unit="2 us", default=250),
        Register("Drive_Mode", 10, 1),
        Register("Operating_Mode", 11, 1, default=3),
        Register("Secondary_ID", 12, 1, default=255),
        Register("Protocol_Type", 13, 1, default=2),
        Register("Homing_Offset", 20, 4, signed=True, unit="pulse"),
        Register("Moving_Threshold", 24, 4, unit="0.229 rpm", default=10),
        Register("Temperature_Limit", 31, 1, unit="degC", default=pick(80, 72)),
        Register("Max_Voltage_Limit", 32, 2, unit="0.1 V", default=pick(160, 140)),
        Register("Min_Voltage_Limit", 34, 2, unit="0.1 V", default=pick(95, 60)),
        Register("PWM_Limit", 36, 2, unit="0.113 %", default=885),
        Register("Velocity_Limit", 44, 4, unit="0.229 rpm", default=pick(200, 265)),
        Register("Max_Position_Limit", 48, 4, unit="pulse", default=4095),
        Register("Min_Position_Limit", 52, 4, unit="pulse", default=0),
        Register("Startup_Configuration", 60, 1),
        Register("Shutdown", 63, 1, default=52),
        Register("Torque_Enable", 64, 1),
        Register("LED", 65, 1),
        Register("Status_Return_Level", 68, 1, default=2),
        Register("Registered_Instruction", 69, 1, writable=False),
        Register("Hardware_Error_Status", 70, 1, writable=False),
        Register("Velocity_I_Gain", 76, 2, default=pick(1920, 1000)),
        Register("Velocity_P_Gain", 78, 2, default=100),
        Register("Position_D_Gain", 80, 2, default=pick(0, 4000)),
        Register("Position_I_Gain", 82, 2, default=0),
        Register("Position_P_Gain", 84, 2, default=pick(800, 640)),
        Register("Feedforward_2nd_Gain", 88, 2),
        Register("Feedforward_1st_Gain", 90, 2),
        Register("Bus_Watchdog", 98, 1, unit="20 ms"),
        Register("Goal_PWM", 100, 2, signed=True, unit="0.113 %", default=885),
        Register("Goal_Velocity", 104, 4, signed=True, unit="0.229 rpm"),
        Register("Profile_Acceleration", 108, 4, unit="ms (time profile)"),
        Register("Profile_Velocity", 112, 4, unit="ms (time profile)"),
        Register("Goal_Position", 116, 4, signed=True, unit="pulse", default=None),
        Register("Realtime_Tick", 120, 2, writable=False, unit="ms"),
        Register("Moving", 122, 1, writable=False),
        Register("Moving_Status", 123, 1, writable=False),
        Register("Present_PWM", 124, 2, signed=True, writable=False, unit="0.113 %"),
        Register("Present_Velocity", 128, 4, signed=True, writable=False, unit="0.229 rpm"),
        Register("Present_Position", 132, 4, signed=True, writable=False, unit="pulse", default=None),
        Register("Velocity_Trajectory", 136, 4, signed=True, writable=False),
        Register("Position_Trajectory", 140, 4, signed=True, writable=False),
        Register("Present_Input_Voltage", 144, 2, writable=False, unit="0.1 V", default=120),
        Register("Present_Temperature", 146, 1, writable=False, unit="degC", default=30),
    ]


def _xm430() -> dict[str, Register]:
    regs = _common(xm=True)
    regs += [
        Register("Current_Limit", 38, 2, unit="2.69 mA", default=1193),
        Register("Goal_Current", 102, 2, signed=True, unit="2.69 mA", default=1193),
        Register("Present_Current", 126, 2, signed=True, writable=False, unit="2.69 mA"),
    ]
    return {r.name: r for r in sorted(regs, key=lambda r: r.address)}


def _xl430() -> dict[str, Register]:
    regs = _common(xm=False)
    regs += [Register("Present_Load", 126, 2, signed=True, writable=False, unit="0.1 %")]
    return {r.name: r for r in sorted(regs, key=lambda r: r.address)}


CONTROL_TABLES: dict[int, dict[str, Register]] = {XM430_W350: _xm430(), XL430_W250: _xl430()}
"""Model number → register name → Register."""

OPERATING_MODES = {XM430_W350: (0, 1, 3, 4, 5, 16), XL430_W250: (1, 3, 4, 16)}
"""Operating modes each model accepts (0 current, 1 velocity, 3 position, 4 extended, 5 current-based, 16 PWM)."""

HARDWARE_ERROR_BITS = {
    0x01: "input voltage error",
    0x04: "overheating",
    0x08: "motor encoder error",
    0x10: "electrical shock",
    0x20: "overload",
}
"""Hardware Error Status (70) bits and their meaning."""

STATUS_ERRORS = {
    0x01: "result fail",
    0x02: "instruction error",
    0x03: "CRC error",
    0x04: "data range error",
    0x05: "data length error",
    0x06: "data limit error",
    0x07: "access error",
}
"""Error numbers in bits 0-6 of a status packet's error byte; bit 7 (0x80) is the Alert flag."""
ALERT_BIT = 0x80


def table_for(model: int) -> dict[str, Register]:
    """The control table of a model number; raises KeyError naming the unknown model."""
    try:
        return CONTROL_TABLES[model]
    except KeyError:
        raise KeyError(f"unknown Dynamixel model number {model}; known: {sorted(MODEL_NAMES)}") from None


def load_register_name(model: int) -> str:
    """Name of the effort register at address 126: Present_Current (XM, mA) or Present_Load (XL, %)."""
    return "Present_Current" if model == XM430_W350 else "Present_Load"


def to_signed(value: int, size: int) -> int:
    """Two's-complement reading of an unsigned ``size``-byte value."""
    bits = 8 * size
    return value - (1 << bits) if value >= 1 << (bits - 1) else value


def to_unsigned(value: int, size: int) -> int:
    """The unsigned ``size``-byte encoding of a possibly negative value."""
    return value & ((1 << (8 * size)) - 1)


def common_register(name: str) -> Register | None:
    """The register ``name`` if every known model has it at the same address and size (e.g. Torque_Enable),
    else None: where it is on a servo whose model has not been read yet."""
    regs = [table.get(name) for table in CONTROL_TABLES.values()]
    if any(reg is None for reg in regs) or len({(reg.address, reg.size) for reg in regs}) != 1:
        return None
    return regs[0]


def register_span(first: str, last: str) -> tuple[int, int]:
    """(address, length in bytes) of the run of the control table from register ``first`` to the end of ``last``.

    A name is placed where the models that have it put it (an XL430 has Present_Load where an XM430 has
    Present_Current), so the run is the same bytes on every model; ValueError when no model has a name, models
    place it differently or ``last`` ends before ``first`` starts.
    """

    def place(name: str) -> tuple[int, int]:
        spans = {(table[name].address, table[name].size) for table in CONTROL_TABLES.values() if name in table}
        if not spans:
            raise ValueError(f"no known model has a register {name}")
        if len(spans) != 1:
            raise ValueError(f"the models place register {name} differently")
        return spans.pop()

    start, _ = place(first)
    address, size = place(last)
    if address + size <= start:
        raise ValueError(f"register {last} ends before {first} starts")
    return start, address + size - start


def position_counts(angle_rad: float) -> float:
    """Present/Goal Position counts, not rounded, for a joint angle (rad): the inverse of ``position_to_radians``."""
    return POSITION_CENTRE + angle_rad / POSITION_RAD_PER_COUNT


def radians_to_position(angle: float, low: int, high: int) -> int:
    """Goal Position counts for a joint angle in rad (2048 = 0 rad, 4096 counts per turn): the nearest count
    inside the servo's Min/Max Position Limit [``low``, ``high``] (counts), which refuses a goal beyond them."""
    return min(max(int(round(position_counts(angle))), low), high)


def position_to_radians(counts: int) -> float:
    """Joint angle in rad for Present/Goal Position counts."""
    return (counts - POSITION_CENTRE) * POSITION_RAD_PER_COUNT
