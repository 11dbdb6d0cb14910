"""A Dynamixel Protocol 2.0 servo bus on dynamixel-sdk: ping, named register read/write, sync read/write, reboot.

Every servo's model is read by ping before its registers are read or written, and registers are found by name in
that model's control table (``control_table.py``); only a Sync Write of a register that every model has in the
same place (an e-stop's Torque Enable) goes out without waiting for pings. Every failure becomes a
``ServoError`` whose message names the servo ID and joint, what failed and what to do: the SDK's communication
result, the status packet's error number, or, when a reply carries the Alert bit, the Hardware Error Status bits.
Transient communication errors are retried a bounded number of times. Protocol 2.0 has no sequence numbers, so
after a failed transaction the line must stay quiet (after a timeout, for a whole reply timeout) before the next
request expecting replies, and a transaction that leaves unread bytes behind, or gets a reply of the wrong length,
counts as failed: a late reply is not taken for the answer to a later request. A sync read succeeds for every
listed servo or raises: partial or stale data is never returned. A vanished serial device raises
``PortLostError`` until ``reconnect()``.

Transactions are serialised by a lock with an urgent lane (``bus.urgent()``), so an e-stop waits for at most
the one transaction in flight, never behind a queue of routine reads.
"""

from __future__ import annotations

import os
import termios
import threading
from collections.abc import Callable, Mapping, Sequence
from contextlib import contextmanager, suppress
from dataclasses import dataclass

import dynamixel_sdk as sdk

from armlab.clock import Clock, WallClock
from armlab.errors import HardwareError
from armlab.hardware.control_table import (
    ALERT_BIT,
    HARDWARE_ERROR_BITS,
    MODEL_NAMES,
    STATUS_ERRORS,
    Register,
    common_register,
    register_span,
    table_for,
    to_signed,
    to_unsigned,
)

BAUDRATE = 1_000_000
SDK_LATENCY_MS = float(sdk.port_handler.LATENCY_TIMER)
"""The USB latency (ms) the SDK assumes when it sizes reply timeouts; FTDI's default is 16 ms."""
DRAIN_QUIET_MS = 1.0
"""After a failed transaction the line must be silent for the latency plus this long (ms of the bus clock) before the
next request, so a late reply cannot be taken for the answer to it."""
DRAIN_MAX_MS = 50.0

_COMM_NAMES = {
    sdk.COMM_PORT_BUSY: "COMM_PORT_BUSY",
    sdk.COMM_TX_FAIL: "COMM_TX_FAIL",
    sdk.COMM_RX_FAIL: "COMM_RX_FAIL",
    sdk.COMM_TX_ERROR: "COMM_TX_ERROR",
    sdk.COMM_RX_WAITING: "COMM_RX_WAITING",
    sdk.COMM_RX_TIMEOUT: "COMM_RX_TIMEOUT",
    sdk.COMM_RX_CORRUPT: "COMM_RX_CORRUPT",
    sdk.COMM_NOT_AVAILABLE: "COMM_NOT_AVAILABLE",
}
_TRANSIENT = {sdk.COMM_PORT_BUSY, sdk.COMM_TX_FAIL, sdk.COMM_RX_FAIL, sdk.COMM_RX_TIMEOUT, sdk.COMM_RX_CORRUPT}
_PACKET = sdk.PacketHandler(2.0)
_IO_ERRORS = (OSError, termios.error)
"""What pyserial raises when the device vanishes (SerialException is an OSError; flushing raises termios.error)."""
_STATUS_ADVICE = {
    0x04: "the value is outside the register's range",
    0x06: "the value is outside the servo's configured limits",
    0x07: "the register is read-only, or EEPROM is locked because torque is on (turn torque off first)",
}


class ServoError(HardwareError):
    """A servo bus failure. ``servo_id`` is None for failures of the port or of a multi-servo transaction."""

    def __init__(
        self,
        message: str,
        *,
        servo_id: int | None = None,
        joint: str | None = None,
        comm_result: int = sdk.COMM_SUCCESS,
        status_error: int = 0,
        hardware_error: int = 0,
    ):
        super().__init__(message)
        self.servo_id = servo_id
        self.joint = joint
        self.comm_result = comm_result
        self.status_error = status_error
        self.hardware_error = hardware_error


class PortLostError(ServoError):
    """The serial device stopped working (unplugged, or the adapter reset); ``reconnect()`` reopens it."""


def hardware_error_names(bits: int) -> list[str]:
    """Names of the set bits of Hardware Error Status (70), e.g. ``["overload"]``."""
    names = [name for mask, name in HARDWARE_ERROR_BITS.items() if bits & mask]
    unknown = bits & ~sum(HARDWARE_ERROR_BITS)
    if unknown:
        names.append(f"unknown bits 0x{unknown:02X}")
    return names


def comm_result_text(result: int) -> str:
    """The SDK's text for a COMM_* result with its constant name, e.g. 'There is no status packet (COMM_RX_TIMEOUT)'."""
    text = _PACKET.getTxRxResult(result).replace("[TxRxResult] ", "").rstrip("!")
    return f"{text} ({_COMM_NAMES.get(result, result)})"


@dataclass(frozen=True)
class PingInfo:
    """What a servo says about itself: model number and name, firmware version."""

    servo_id: int
    model: int
    firmware: int

    @property
    def model_name(self) -> str:
        return MODEL_NAMES.get(self.model, f"unknown model {self.model}")


class _BusLock:
    """Mutual exclusion for bus transactions with an urgent lane, re-entrant for the thread holding it.

    A normal holder waits while an urgent one is waiting, so an urgent caller gets the bus as soon as the
    transaction in flight ends. Waits go through ``clock``.
    """

    def __init__(self, clock: Clock):
        self._cond = clock.condition()
        self._owner: int | None = None
        self._depth = 0
        self._urgent_waiting = 0

    @contextmanager
    def hold(self, urgent: bool = False):
        me = threading.get_ident()
        with self._cond:
            if self._owner != me:
                if urgent:
                    self._urgent_waiting += 1
                try:
                    while self._owner is not None or (not urgent and self._urgent_waiting):
                        self._cond.wait()
                finally:
                    if urgent:
                        self._urgent_waiting -= 1
                self._owner = me
            self._depth += 1
        try:
            yield
        finally:
            with self._cond:
                self._depth -= 1
                if self._depth == 0:
                    self._owner = None
                    self._cond.notify_all()


class ClockedPortHandler(sdk.PortHandler):
    """The SDK port on the bus's clock: waiting for reply bytes through the clock instead of spinning, timing
    replies in clock time, with a configurable latency.

    The SDK sizes its reply timeouts as bytes·tx_time + 2·latency + 2 ms with a fixed 16 ms latency; here the
    latency is the adapter's real latency timer when known (1 ms with the udev rule). Every byte written, read
    or discarded is told to the clock (the simulated clock follows the bytes through the virtual chain's pty).
    """

    def __init__(self, port_name: str, latency_ms: float, clock: Clock):
        super().__init__(port_name)
        self.latency_ms = latency_ms
        self.last_timeout_ms = 0.0
        self.clock = clock

    def getCurrentTime(self):  # noqa: N802 (SDK name)
        return self.clock.now() * 1000.0

    def setPacketTimeout(self, packet_length):  # noqa: N802 (SDK name)
        self.packet_start_time = self.getCurrentTime()
        self.packet_timeout = self.tx_time_per_byte * packet_length + 2.0 * self.latency_ms + 2.0
        self.last_timeout_ms = self.packet_timeout

    def writePort(self, packet):  # noqa: N802 (SDK name)
        written = self.ser.write(packet)
        self.clock.sent(self.ser.fileno(), written or 0)
        return written

    def readPort(self, length):  # noqa: N802 (SDK name)
        if self.ser.in_waiting == 0:
            remaining_ms = self.packet_timeout - self.getTimeSinceStart()
            if remaining_ms > 0:  # a microsecond past the timeout, so that the SDK sees it over when woken
                self.clock.wait_readable([self.ser.fileno()], remaining_ms / 1000.0 + 1e-6)
        data = self.ser.read(length)
        self.clock.received(self.ser.fileno(), len(data))
        return data

    def clearPort(self):  # noqa: N802 (SDK name)
        self.discard_input()

    def discard_input(self) -> None:
        """Throw away what has arrived and not been read."""
        self.clock.received(self.ser.fileno(), self.ser.in_waiting)
        self.ser.reset_input_buffer()

    def drain(self, quiet_ms: float) -> None:
        """Wait until the line has been quiet for ``quiet_ms`` (late replies have arrived), then discard the input."""
        waited_ms = 0.0
        while waited_ms < DRAIN_MAX_MS:
            if not self.clock.wait_readable([self.ser.fileno()], quiet_ms / 1000.0):
                break
            self.discard_input()
            waited_ms += quiet_ms
        self.discard_input()


def usb_latency_ms(port_name: str) -> float | None:
    """The FTDI latency timer (ms) of a USB serial device from sysfs, or None when it has none (e.g. a pty)."""
    tty = os.path.basename(os.path.realpath(port_name))
    try:
        with open(f"/sys/bus/usb-serial/devices/{tty}/latency_timer") as f:
            return float(f.read().strip())
    except (OSError, ValueError):
        return None


class DynamixelBus:
    """One serial port with Protocol 2.0 servos on it.

    ``names`` maps servo IDs to joint names for messages. ``retries`` is how many times a transient
    communication error is retried (so 1 + retries attempts). ``latency_ms`` is the adapter latency used to
    size reply timeouts; None reads it from sysfs, falling back to the SDK's 16 ms. Replies are timed, and every
    wait made, on ``clock`` (real time by default).
    """

    def __init__(
        self,
        port_name: str,
        *,
        baudrate: int = BAUDRATE,
        names: Mapping[int, str] | None = None,
        retries: int = 2,
        latency_ms: float | None = None,
        clock: Clock | None = None,
    ):
        self.port_name = port_name
        self.clock = clock or WallClock()
        self.baudrate = baudrate
        self.names = dict(names or {})
        self.retries = retries
        self.latency_ms = latency_ms
        self.timeout_latency_ms = SDK_LATENCY_MS
        """The adapter latency (ms) the reply timeouts of the open port are sized for."""
        self.models: dict[int, int] = {}
        self._packet = _PACKET
        self._port: ClockedPortHandler | None = None
        self._lost = False
        self._drain_ms = 0.0
        """After a failed transaction: how long (ms) the line must be quiet before the next request."""
        self._lock = _BusLock(self.clock)
        self._sync_reads: dict[tuple, sdk.GroupSyncRead] = {}

    # --- port ---------------------------------------------------------------------------------------------

    def open(self) -> DynamixelBus:
        """Open the port at the bus baud rate; raises ServoError naming the port and what to do."""
        latency = self.latency_ms if self.latency_ms is not None else usb_latency_ms(self.port_name)
        self.timeout_latency_ms = SDK_LATENCY_MS if latency is None else latency
        port = ClockedPortHandler(self.port_name, self.timeout_latency_ms, self.clock)
        port.baudrate = self.baudrate  # openPort() opens at this rate (False if the SDK does not offer it)
        try:
            opened = port.openPort()
        except _IO_ERRORS as exc:
            raise ServoError(
                f"cannot open serial port {self.port_name}: {exc}. Check that the U2D2 is plugged in, that "
                f"the name is right (armlab doctor lists adapters) and that you may use it (install the udev "
                f"rule or join the dialout group)."
            ) from exc
        if not opened:
            raise ServoError(f"cannot set serial port {self.port_name} to {self.baudrate} baud; use 1000000.")
        with self._lock.hold(urgent=True):
            self._port = port
            self._lost = False
            self._drain_ms = 0.0
            self._sync_reads.clear()
        return self

    def close(self) -> None:
        """Close the port (safe to call twice or on a lost port)."""
        with self._lock.hold(urgent=True):
            port, self._port = self._port, None
            self._sync_reads.clear()
            if port is not None and port.is_open:
                with suppress(*_IO_ERRORS):
                    port.closePort()

    def reconnect(self) -> None:
        """Close and reopen the port (after an unplug); servo models are re-read on the next access."""
        self.close()
        self.models.clear()
        self.open()

    @property
    def lost(self) -> bool:
        """True once the serial device has failed, until ``reconnect()``."""
        return self._lost

    def check_open(self) -> None:
        """Raise PortLostError if the port has been lost, ServoError if it is not open."""
        if self._lost:
            raise self._lost_error()
        if self._port is None:
            raise ServoError(f"serial port {self.port_name} is not open.")

    def __enter__(self) -> DynamixelBus:
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()

    @contextmanager
    def urgent(self):
        """Hold the bus for a sequence of transactions, ahead of any waiting routine ones (e-stop)."""
        with self._lock.hold(urgent=True):
            yield

    # --- naming and decoding --------------------------------------------------------------------------------

    def label(self, servo_id: int) -> str:
        """'servo 4 (elbow)' for messages."""
        joint = self.names.get(servo_id)
        return f"servo {servo_id} ({joint})" if joint else f"servo {servo_id}"

    @property
    def simulated(self) -> bool:
        """True when the servos are the virtual chain's (on a simulated clock): there is no cable to check."""
        return self.clock.simulated

    @property
    def lost_description(self) -> str:
        """What a lost port means and what to check, e.g. 'serial port /dev/ttyDXL lost — check the U2D2 USB cable'."""
        advice = "the simulated chain's port was closed" if self.simulated else "check the U2D2 USB cable"
        return f"serial port {self.port_name} lost — {advice}"

    def _lost_error(self, exc: BaseException | None = None) -> PortLostError:
        self._lost = True
        detail = f" ({exc})" if exc else ""
        return PortLostError(f"{self.lost_description}, then reconnect{detail}.", comm_result=sdk.COMM_TX_FAIL)

    def _comm_error(self, servo_id: int | None, action: str, result: int, ids: Sequence[int] = ()) -> ServoError:
        who = self.label(servo_id) if servo_id is not None else f"servos {list(ids)}"
        if self.simulated:
            advice = (f"in simulation: the simulated {'servo' if servo_id is not None else 'servos'} did not answer "
                      "(a fault made in the simulated chain, or a fault of the simulator; there is no cable to check)")
        elif servo_id is not None:
            advice = "check the servo's power and daisy-chain cable"
        else:
            advice = "check power and the daisy-chain cables; a single read of each servo shows which one is missing"
        return ServoError(
            f"{who}: {action} failed after {1 + self.retries} attempts — {comm_result_text(result)}; {advice}.",
            servo_id=servo_id,
            joint=self.names.get(servo_id) if servo_id is not None else None,
            comm_result=result,
        )

    def _status_error(self, servo_id: int, action: str, error: int) -> ServoError:
        number = error & ~ALERT_BIT
        name = STATUS_ERRORS.get(number, f"unknown error {number}")
        advice = _STATUS_ADVICE.get(number, "check the value and the servo's configuration")
        return ServoError(
            f"{self.label(servo_id)}: {action} refused — {name} (status error {number}); {advice}.",
            servo_id=servo_id,
            joint=self.names.get(servo_id),
            status_error=number,
        )

    def hardware_error(self, servo_id: int, bits: int, action: str = "") -> ServoError:
        """The ServoError for a servo reporting Hardware Error Status ``bits``."""
        what = f"{action}: " if action else ""
        return ServoError(
            f"{self.label(servo_id)}: {what}hardware error — {', '.join(hardware_error_names(bits))} "
            f"(Hardware_Error_Status 0x{bits:02X}); torque is off until the servo is rebooted. Remove the cause "
            f"(load, heat, supply voltage) and reboot it.",
            servo_id=servo_id,
            joint=self.names.get(servo_id),
            hardware_error=bits,
        )

    # --- transactions --------------------------------------------------------------------------------------

    def _io(self, call: Callable[[], tuple], urgent: bool = False, replies: bool = True) -> tuple:
        """Run one SDK call returning (value, result, error) under the bus lock; an I/O failure → PortLostError.

        After a failure the line is drained before the next call that waits for ``replies``; a write-only
        packet (an e-stop's Sync Write) goes out at once.
        """
        with self._lock.hold(urgent=urgent):
            self.check_open()
            port = self._port
            try:
                if replies and self._drain_ms:
                    port.drain(self._drain_ms)
                    self._drain_ms = 0.0
                out = call()
                if replies and out[1] == sdk.COMM_SUCCESS and port.ser.in_waiting:
                    out = (out[0], sdk.COMM_RX_CORRUPT, out[2])  # bytes beyond the replies: out of step
                if out[1] != sdk.COMM_SUCCESS:
                    if not os.path.exists(self.port_name):
                        raise self._lost_error()
                    self._drain_ms = self._quiet_after(out[1])
            except _IO_ERRORS as exc:
                port.is_using = False
                raise self._lost_error(exc) from exc
            except IndexError:  # the SDK indexing into a status packet shorter than it expects
                port.is_using = False
                self._drain_ms = self._quiet_after(sdk.COMM_RX_CORRUPT)
                return None, sdk.COMM_RX_CORRUPT, 0
            return out

    def _quiet_after(self, result: int) -> float:
        """Silence (ms) to wait for after a failure. A bad packet has arrived with its neighbours; a missing one
        may still come, so after a timeout the line must stay quiet as long as a whole reply timeout."""
        quiet = self._port.latency_ms + DRAIN_QUIET_MS
        return max(quiet, self._port.last_timeout_ms) if result == sdk.COMM_RX_TIMEOUT else quiet

    def _transact(
        self,
        servo_id: int,
        action: str,
        call: Callable[[], tuple],
        *,
        ignore_alert: bool = False,
        retries: int | None = None,
        urgent: bool = False,
    ):
        """Run a (value, result, error) SDK call with bounded retries and decode its failure."""
        retries = self.retries if retries is None else retries
        for _ in range(1 + retries):
            value, result, error = self._io(call, urgent)
            if result not in _TRANSIENT:
                break
        if result != sdk.COMM_SUCCESS:
            raise self._comm_error(servo_id, action, result)
        if error & ~ALERT_BIT:
            raise self._status_error(servo_id, action, error)
        if error & ALERT_BIT and not ignore_alert:
            raise self.hardware_error(servo_id, self.read(servo_id, "Hardware_Error_Status", ignore_alert=True), action)
        return value

    def ping(self, servo_id: int, *, retries: int | None = None) -> PingInfo:
        """Ping a servo: its model number (remembered for register access) and firmware version."""
        model = self._transact(
            servo_id, "ping", lambda: self._packet.ping(self._port, servo_id), ignore_alert=True, retries=retries
        )
        if model not in MODEL_NAMES:
            raise ServoError(
                f"{self.label(servo_id)}: unknown model number {model}; expected one of "
                f"{', '.join(f'{n} ({m})' for m, n in MODEL_NAMES.items())}.",
                servo_id=servo_id,
                joint=self.names.get(servo_id),
            )
        self.models[servo_id] = model
        firmware_reg = table_for(model)["Firmware_Version"]
        firmware = self._read_raw(servo_id, firmware_reg, ignore_alert=True, retries=retries)
        return PingInfo(servo_id, model, firmware)

    def scan(self) -> list[PingInfo]:
        """Every servo that answers a broadcast ping, by ID (empty when none answers)."""
        found, result, _ = self._io(lambda: (*self._packet.broadcastPing(self._port), 0))
        if result not in (sdk.COMM_SUCCESS, sdk.COMM_RX_TIMEOUT):
            raise self._comm_error(None, "broadcast ping", result)
        self.models.update({i: model for i, (model, _) in found.items() if model in MODEL_NAMES})
        return [PingInfo(i, model, firmware) for i, (model, firmware) in sorted(found.items())]

    def register(self, servo_id: int, name: str) -> Register:
        """A register of this servo's model (pinging it first if its model is not yet known)."""
        if servo_id not in self.models:
            self.ping(servo_id)
        try:
            return table_for(self.models[servo_id])[name]
        except KeyError:
            raise ServoError(
                f"{self.label(servo_id)} ({MODEL_NAMES.get(self.models[servo_id])}) has no register {name}.",
                servo_id=servo_id,
                joint=self.names.get(servo_id),
            ) from None

    def _read_raw(self, servo_id: int, reg: Register, **kw) -> int:
        reads = {1: self._packet.read1ByteTxRx, 2: self._packet.read2ByteTxRx, 4: self._packet.read4ByteTxRx}
        raw = self._transact(
            servo_id, f"read {reg.name}", lambda: reads[reg.size](self._port, servo_id, reg.address), **kw
        )
        return to_signed(raw, reg.size) if reg.signed else raw

    def read(self, servo_id: int, name: str, *, ignore_alert: bool = False, retries: int | None = None) -> int:
        """Read a named register (signed registers come back signed)."""
        return self._read_raw(servo_id, self.register(servo_id, name), ignore_alert=ignore_alert, retries=retries)

    def write(
        self,
        servo_id: int,
        name: str,
        value: int,
        *,
        ignore_alert: bool = False,
        retries: int | None = None,
        urgent: bool = False,
    ) -> None:
        """Write a named register and wait for the servo's confirmation."""
        reg = self.register(servo_id, name)
        if not reg.writable:
            raise ServoError(
                f"{self.label(servo_id)}: {name} is read-only; read it instead.",
                servo_id=servo_id,
                joint=self.names.get(servo_id),
            )
        writes = {1: self._packet.write1ByteTxRx, 2: self._packet.write2ByteTxRx, 4: self._packet.write4ByteTxRx}
        data = to_unsigned(int(value), reg.size)

        def call():
            result, error = writes[reg.size](self._port, servo_id, reg.address, data)
            return None, result, error

        self._transact(
            servo_id, f"write {name} = {value}", call, ignore_alert=ignore_alert, retries=retries, urgent=urgent
        )

    def reboot(self, servo_id: int) -> None:
        """Send Reboot; the servo restarts with RAM at its defaults (torque off, profiles 0)."""

        def call():
            result, error = self._packet.reboot(self._port, servo_id)
            return None, result, error

        self._transact(servo_id, "reboot", call, ignore_alert=True)
        self.models.pop(servo_id, None)

    def _shared_span(self, ids: Sequence[int], name: str) -> tuple[int, int]:
        """Address and size of ``name`` on every servo of ``ids``. A servo whose model is not known yet (just
        reconnected) is not pinged for a register every model has in the same place, so a broadcast such as an
        e-stop's never waits for pings."""
        common = common_register(name)
        regs = [common if common and i not in self.models else self.register(i, name) for i in ids]
        spans = {(r.address, r.size) for r in regs}
        if len(spans) != 1:
            raise ServoError(f"{name} is at different addresses on servos {list(ids)}; write them one by one.")
        return spans.pop()

    def sync_read(self, ids: Sequence[int], first: str, last: str | None = None, *, spare_bytes: int = 0
                  ) -> dict[int, dict[str, int]]:
        """One Sync Read of the registers ``first`` to ``last`` (default: ``first`` alone) and ``spare_bytes``
        after them (``control_table.register_span``); per servo, every register of its model inside the bytes.

        Raises ServoError unless every listed servo answered with a valid packet.
        """
        start, length = register_span(first, last or first)
        length += spare_bytes
        ids = tuple(ids)
        for servo_id in ids:
            if servo_id not in self.models:
                self.ping(servo_id)
        key = (start, length, ids)
        with self._lock.hold():
            group = self._sync_reads.get(key)
            if group is None:
                group = sdk.GroupSyncRead(self._port, self._packet, start, length)
                for servo_id in ids:
                    group.addParam(servo_id)
                self._sync_reads[key] = group

        def attempt():
            # The group object is shared by every caller of this read, so its replies are copied out here,
            # under the bus lock, before another thread can run the same read.
            result = group.txRxPacket()
            replies = {i: bytes(group.data_dict[i]) for i in ids} if result == sdk.COMM_SUCCESS else {}
            if replies and any(len(data) != length for data in replies.values()):
                result = sdk.COMM_RX_CORRUPT  # a reply to some other request
            return replies, result, 0

        for _ in range(1 + self.retries):
            replies, result, _ = self._io(attempt)
            if result not in _TRANSIENT:
                break
        if result != sdk.COMM_SUCCESS:
            raise self._comm_error(None, f"sync read of {first}" + (f" to {last}" if last else ""), result, ids)
        out = {}
        for servo_id in ids:
            data = replies[servo_id]
            values = {}
            for reg in table_for(self.models[servo_id]).values():
                if start <= reg.address and reg.address + reg.size <= start + length:
                    offset = reg.address - start
                    raw = int.from_bytes(data[offset : offset + reg.size], "little")
                    values[reg.name] = to_signed(raw, reg.size) if reg.signed else raw
            out[servo_id] = values
        return out

    def sync_write(self, name: str, values: Mapping[int, int], *, urgent: bool = False) -> None:
        """One Sync Write of a named register to several servos (no replies: the servos do not confirm)."""
        address, size = self._shared_span(list(values), name)
        with self._lock.hold(urgent=urgent):
            group = sdk.GroupSyncWrite(self._port, self._packet, address, size)
            for servo_id, value in values.items():
                group.addParam(servo_id, list(to_unsigned(int(value), size).to_bytes(size, "little")))
            _, result, _ = self._io(lambda: (None, group.txPacket(), 0), urgent, replies=False)
        if result != sdk.COMM_SUCCESS:
            raise self._comm_error(None, f"sync write of {name}", result, list(values))
