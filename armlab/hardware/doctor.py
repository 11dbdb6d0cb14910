"""Checks behind ``armlab doctor`` for the arm: the U2D2 adapter, its permissions and latency, every servo.

Each check says what it found and, for a problem, how to fix it. ``run_arm_checks(port)`` runs them all; with
``port=None`` the U2D2 (FTDI 0403:6014) is looked up among the serial ports, and a ``port`` such as the virtual
servo chain's pty is checked as given.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

from serial.tools import list_ports

from armlab.clock import Clock
from armlab.hardware.arm import ALL_IDS, SERVO_NAMES
from armlab.hardware.checks import Check
from armlab.hardware.dynamixel import DynamixelBus, ServoError, hardware_error_names, usb_latency_ms

U2D2_VID, U2D2_PID = 0x0403, 0x6014
U2D2_LINK = "/dev/ttyDXL"
WANTED_LATENCY_MS = 1.0
MIN_FIRMWARE = 42
"""Time-based profiles (Drive Mode bit 2) need firmware V42 or later."""
TEMPERATURE_MARGIN_C = 10
UDEV_RULE = Path(__file__).resolve().parents[2] / "resources" / "70-armlab-u2d2.rules"
UDEV_HINT = f"install the udev rule (instructions at the top of resources/{UDEV_RULE.name})"
UDEV_RULES_DIR = Path("/etc/udev/rules.d")
OPEN_TO_ALL = re.compile(r'ATTRS\{idProduct\}=="6014".*MODE:?="0?666"|MODE:?="0?666".*ATTRS\{idProduct\}=="6014"')
"""A udev rule line giving FTDI 6014 adapters (the U2D2) to every user."""


def render(checks: list[Check]) -> str:
    """The checks as text, one line each, with the fix indented below every warning and problem."""
    marks = {"ok": "  ok   ", "warning": "WARNING", "problem": "PROBLEM"}
    lines = []
    for check in checks:
        lines.append(f"[{marks[check.status]}] {check.name}: {check.detail}")
        if check.fix:
            lines.append(f"          fix: {check.fix}")
    return "\n".join(lines)


def find_u2d2() -> list[str]:
    """Device paths of connected U2D2 adapters (by USB vendor and product ID)."""
    return sorted(p.device for p in list_ports.comports() if (p.vid, p.pid) == (U2D2_VID, U2D2_PID))


def run_arm_checks(port: str | None = None, clock: Clock | None = None) -> list[Check]:
    """Adapter, permission, latency and per-servo checks; ``port`` None finds the U2D2 by USB ID. ``clock`` is the
    bus's (real time unless the servos on the port run on another clock, like the virtual chain's)."""
    checks: list[Check] = []
    if port is None:
        port = _find_port(checks)
        if port is None:
            return checks
    elif not os.path.exists(port):
        checks.append(Check("serial port", "problem", f"{port} does not exist", "check the name; " + UDEV_HINT))
        return checks
    else:
        checks.append(Check("serial port", "ok", f"{port} → {os.path.realpath(port)}"))
    checks.append(_permission_check(port))
    checks.append(_latency_check(port))
    if checks[-2].ok:
        checks.extend(_servo_checks(port, clock))
    return checks


def _find_port(checks: list[Check]) -> str | None:
    adapters = find_u2d2()
    if not adapters:
        checks.append(
            Check(
                "U2D2 adapter",
                "problem",
                "no USB serial device with ID 0403:6014 (FTDI, as on the ROBOTIS U2D2)",
                "plug the U2D2 into a USB port (lsusb should list 0403:6014) and power the arm; or give --port",
            )
        )
        return None
    checks.append(Check("U2D2 adapter", "ok", ", ".join(adapters)))
    rule = udev_rule_check()
    if rule is not None:
        checks.append(rule)
    if os.path.realpath(U2D2_LINK) in adapters:
        checks.append(Check("ttyDXL link", "ok", f"{U2D2_LINK} → {os.path.realpath(U2D2_LINK)}"))
        return U2D2_LINK
    checks.append(Check("ttyDXL link", "warning", f"{U2D2_LINK} is missing; using {adapters[0]}", UDEV_HINT))
    return adapters[0]


def _permission_check(port: str) -> Check:
    if os.access(port, os.R_OK | os.W_OK):
        return Check("permissions", "ok", f"{port} is readable and writable")
    return Check(
        "permissions",
        "problem",
        f"no read/write access to {port}",
        UDEV_HINT + " (it gives the port to the user at the computer and the dialout group), or "
        "`sudo usermod -aG dialout $USER` and log in again",
    )


def udev_rule_check(rules_dir: Path = UDEV_RULES_DIR) -> Check | None:
    """A warning for installed udev rules that let every user open the U2D2 (mode 0666, as older ArmLab and
    Interbotix rules do), ok when the station's rule is installed unchanged, None when neither is there (the
    ttyDXL and permission checks then say how to install it)."""
    if not rules_dir.is_dir():
        return None
    open_to_all = [f"{path}:{number}" for path in sorted(rules_dir.glob("*.rules"))
                   for number, line in enumerate(_lines(path), 1)
                   if OPEN_TO_ALL.search(line) and not line.lstrip().startswith("#")]
    if open_to_all:
        return Check("udev rule", "warning", f"{', '.join(open_to_all)} lets every user open the U2D2 (mode 0666)",
                     f"delete that rule (sudo rm the file, or edit the line), then {UDEV_HINT}")
    installed = rules_dir / UDEV_RULE.name
    if not installed.exists():
        return None
    if _lines(installed) != _lines(UDEV_RULE):
        return Check("udev rule", "warning", f"{installed} differs from the station's {UDEV_RULE.name}",
                     f"install the current one: {UDEV_HINT}")
    return Check("udev rule", "ok", f"{installed} is the station's")


def _lines(path: Path) -> list[str]:
    try:
        return path.read_text(errors="replace").splitlines()
    except OSError:
        return []


def _latency_check(port: str) -> Check:
    latency = usb_latency_ms(port)
    tty = os.path.basename(os.path.realpath(port))
    if latency is None:
        device = os.path.realpath(port)
        return Check("latency timer", "ok", f"{device} is not a USB serial device; no latency timer to set")
    if latency <= WANTED_LATENCY_MS:
        return Check("latency timer", "ok", f"{latency:g} ms")
    return Check(
        "latency timer",
        "warning",
        f"{latency:g} ms: replies wait that long in the adapter, too slow for 100 Hz joint states",
        f"echo 1 | sudo tee /sys/bus/usb-serial/devices/{tty}/latency_timer, or " + UDEV_HINT,
    )


def _servo_checks(port: str, clock: Clock | None) -> list[Check]:
    bus = DynamixelBus(port, names=SERVO_NAMES, clock=clock)
    try:
        bus.open()
    except ServoError as exc:  # its cause alone: the bus's own advice would send the reader back to this doctor
        found = f"cannot open {port}: {exc.__cause__}" if exc.__cause__ else str(exc)
        return [Check("servo bus", "problem", found, "close other programs using the port; " + UDEV_HINT)]
    try:
        return [_servo_check(bus, sid) for sid in ALL_IDS]
    finally:
        bus.close()


def _servo_check(bus: DynamixelBus, sid: int) -> Check:
    name = bus.label(sid)
    try:
        info = bus.ping(sid)
        read = {
            reg: bus.read(sid, reg, ignore_alert=True)
            for reg in (
                "Present_Temperature",
                "Temperature_Limit",
                "Present_Input_Voltage",
                "Min_Voltage_Limit",
                "Max_Voltage_Limit",
                "Hardware_Error_Status",
            )
        }
    except ServoError as exc:
        return Check(
            name,
            "problem",
            f"not answering ({exc})",
            f"check the daisy-chain cable into servo {sid} and the 12 V supply; a servo with another ID or baud "
            f"rate does not answer (scan for it with Dynamixel Wizard)",
        )
    volts = read["Present_Input_Voltage"] / 10
    detail = (
        f"{info.model_name}, firmware {info.firmware}, {read['Present_Temperature']} °C, {volts:.1f} V, "
        f"hardware error {', '.join(hardware_error_names(read['Hardware_Error_Status'])) or 'none'}"
    )
    bits = read["Hardware_Error_Status"]
    if bits:
        return Check(
            name,
            "problem",
            detail,
            "remove the cause (overload: free the joint; overheating: let it cool; input voltage: check the "
            "12 V supply), then reboot the servo (the station reboots servos in error when it starts)",
        )
    if info.firmware < MIN_FIRMWARE:
        return Check(name, "problem", detail, f"update its firmware to V{MIN_FIRMWARE} or later with Dynamixel Wizard")
    if not read["Min_Voltage_Limit"] <= read["Present_Input_Voltage"] <= read["Max_Voltage_Limit"]:
        low, high = read["Min_Voltage_Limit"] / 10, read["Max_Voltage_Limit"] / 10
        return Check(name, "problem", detail, f"supply {low:.1f}-{high:.1f} V; check the 12 V power supply")
    if read["Present_Temperature"] >= read["Temperature_Limit"] - TEMPERATURE_MARGIN_C:
        return Check(name, "warning", detail, f"near its {read['Temperature_Limit']} °C limit; let it cool")
    return Check(name, "ok", detail)
