"""A virtual chain of Dynamixel servos behind a pseudo-terminal, spoken to with real Protocol 2.0 bytes.

``VirtualServoChain.port_name`` is a stable path (a symlink in a private temporary directory pointing at the
pty slave) that the real ``dynamixel_sdk`` opens like ``/dev/ttyDXL``. One thread of the chain's clock waits on
the pty master, parses instruction packets and writes the servos' status packets once request and replies have
crossed the line at 1 Mbaud (``LINE_S_PER_BYTE``, clock time); the clock follows the bytes through the pty. Baud
rate is otherwise irrelevant on a pty and is not checked. ``unplug()`` closes the pty (the SDK then gets I/O
errors and the path disappears); ``replug()`` opens a new pty behind the *same* path, so a driver can reconnect
by port name. Injected faults: dropped or corrupted status packets (``set_reply_faults``), a servo that ignores
the bus (``VirtualServo.set_responsive``), a servo that misses Sync Write packets but hears everything else
(``miss_sync_writes``).

``rx200_chain`` builds the seven servos of an Interbotix RX200 in factory state, resting in the sleep pose.
"""

from __future__ import annotations

import contextlib
import logging
import os
import random
import shutil
import tempfile
import threading
import tty
from collections.abc import Callable, Iterable, Set

from armlab.clock import Clock
from armlab.errors import HardwareError
from armlab.hardware.control_table import XL430_W250, XM430_W350, position_counts
from armlab.hardware.sim import protocol2 as p2
from armlab.hardware.sim.servo_model import (
    COUNTS_PER_TURN,
    CRC_ERROR,
    INSTRUCTION_ERROR,
    VirtualServo,
    couple_mirrored,
)
from armlab.kinematics.gripper import CLOSED_ANGLE, OPEN_ANGLE

__all__ = ["VirtualServo", "VirtualServoChain", "rx200_chain", "RX200_JOINTS", "RX200_MODELS"]

log = logging.getLogger(__name__)

QUIET_GAP_S = 0.1
"""Seconds (clock) of silence after which a half-received packet is dropped."""
LINE_S_PER_BYTE = 10e-6
"""Time (s) a byte takes on the bus at 1 Mbaud (10 bits): a status packet goes out once its request and it have
crossed the line."""


class VirtualServoChain:
    """Servos sharing one virtual bus on a pty, their physics timed by ``clock``.

    Use as a context manager, or call ``start`` and finally ``stop`` (which also removes the port's directory).
    """

    def __init__(self, servos: Iterable[VirtualServo], clock: Clock):
        self._servos = list(servos)
        ids = [s.id for s in self._servos]
        if len(set(ids)) != len(ids):
            raise HardwareError(f"virtual servo chain: duplicate servo IDs in {ids}; give every servo its own ID")
        for servo in self._servos:
            servo.attach_clock(clock)
        self._clock = clock
        self._dir = tempfile.mkdtemp(prefix="armlab-dxl-")
        self.port_name = os.path.join(self._dir, "ttyDXL")
        """Stable path of the virtual port (a symlink to the current pty slave)."""
        self._master: int | None = None
        self._slave: int | None = None
        self._wake: tuple[int, int] | None = None
        self._thread = None
        self._fault_lock = threading.Lock()
        self._drop = self._corrupt = 0.0
        self._rng = random.Random(0)
        self._sync_writes_to_miss: dict[VirtualServo, int] = {}
        self.before_answer: Callable[[], None] | None = None
        """Called on the I/O thread before each batch of packets is handled (the workcell steps its world there,
        so every reply reflects the world at that moment)."""

    # ----- lifecycle ----------------------------------------------------------------------------------------

    def start(self) -> VirtualServoChain:
        """Open the pty and start answering packets (no-op when already running)."""
        if self._thread is None:
            self._open()
        return self

    def stop(self) -> None:
        """Stop answering, close the pty and remove the port path (``start`` may open it again)."""
        self._close()
        shutil.rmtree(self._dir, ignore_errors=True)

    def __enter__(self) -> VirtualServoChain:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def unplug(self) -> None:
        """Simulate the USB adapter disappearing: the pty closes (SDK I/O fails) and ``port_name`` vanishes."""
        self._close()

    def replug(self) -> None:
        """Bring the adapter back: a fresh pty behind the same ``port_name``; servo states are kept."""
        self.start()

    # ----- access -------------------------------------------------------------------------------------------

    def servo(self, servo_id: int) -> VirtualServo:
        """The servo whose present ID is ``servo_id``."""
        for servo in self._servos:
            if servo.id == servo_id:
                return servo
        raise HardwareError(f"virtual servo chain has no servo with ID {servo_id}; IDs: "
                            f"{sorted(s.id for s in self._servos)}")

    def set_reply_faults(self, drop: float = 0.0, corrupt: float = 0.0, seed: int = 0) -> None:
        """Drop a fraction ``drop`` of status packets and corrupt (one flipped byte, bad CRC) ``corrupt``."""
        if drop < 0 or corrupt < 0 or drop + corrupt > 1:
            raise HardwareError(f"reply fault fractions must be ≥ 0 and sum to ≤ 1, got drop={drop}, "
                                f"corrupt={corrupt}")
        with self._fault_lock:
            self._drop, self._corrupt = drop, corrupt
            self._rng = random.Random(seed)

    def miss_sync_writes(self, servo_id: int, count: int = 1) -> None:
        """Make servo ``servo_id`` miss the next ``count`` Sync Write packets on the line (noise at its end: it
        carries out neither its own entry nor one for its Secondary ID), while it hears and answers everything
        else."""
        servo = self.servo(servo_id)
        with self._fault_lock:
            self._sync_writes_to_miss[servo] = count

    def _missing_this_sync_write(self) -> set[VirtualServo]:
        """The servos that miss the Sync Write packet being handled (each such fault is used up by one)."""
        with self._fault_lock:
            missing = {servo for servo, count in self._sync_writes_to_miss.items() if count > 0}
            for servo in missing:
                self._sync_writes_to_miss[servo] -= 1
            return missing

    # ----- pty and I/O thread -------------------------------------------------------------------------------

    def _open(self) -> None:
        os.makedirs(self._dir, exist_ok=True)
        master, slave = os.openpty()
        tty.setraw(master)
        tty.setraw(slave)
        link = self.port_name + ".new"
        with contextlib.suppress(FileNotFoundError):
            os.unlink(link)
        os.symlink(os.ttyname(slave), link)
        os.replace(link, self.port_name)
        self._master, self._slave = master, slave
        self._clock.link_pty(master, slave)
        self._wake = os.pipe()
        wake = self._wake[0]
        self._thread = self._clock.thread(lambda: self._serve(master, wake), "virtual-servo-chain")
        self._thread.start()

    def _close(self) -> None:
        if self._thread is None:
            return
        os.write(self._wake[1], b"x")
        self._thread.join()
        self._clock.unlink_pty(self._master)
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self.port_name)
        for fd in (self._master, self._slave, *self._wake):
            os.close(fd)
        self._thread = self._master = self._slave = self._wake = None

    def _serve(self, master: int, wake: int) -> None:
        """I/O thread: block on the pty master, answer every complete packet, until woken to stop."""
        parser = p2.PacketParser()
        clock = self._clock
        while True:
            ready = clock.wait_readable([master, wake], QUIET_GAP_S if parser.pending else None)
            if wake in ready:
                return
            if not ready:
                parser.clear()
                continue
            try:
                data = os.read(master, 4096)
            except OSError:
                return
            clock.received(master, len(data))
            replies = []
            packets = parser.feed(data)
            if packets and self.before_answer is not None:
                try:
                    self.before_answer()
                except Exception:  # a bug there must not kill the bus
                    log.exception("virtual servo chain: the before-answer hook failed")
            for packet in packets:
                try:
                    replies.extend(self._dispatch(packet))
                except Exception:  # a bug here must not kill the bus
                    log.exception("virtual servo chain failed to handle %s", packet)
            out = self._apply_faults(replies)
            if out:
                clock.sleep(LINE_S_PER_BYTE * (len(data) + len(out)))
            try:
                while out:
                    written = os.write(master, out)
                    clock.sent(master, written)
                    out = out[written:]
            except OSError:
                return

    def _apply_faults(self, replies: list[bytes]) -> bytes:
        with self._fault_lock:
            if not (self._drop or self._corrupt):
                return b"".join(replies)
            kept = []
            for reply in replies:
                roll = self._rng.random()
                if roll < self._drop:
                    continue
                if roll < self._drop + self._corrupt:
                    index = self._rng.randrange(8, len(reply))
                    reply = reply[:index] + bytes([reply[index] ^ 0xFF]) + reply[index + 1:]
                kept.append(reply)
            return b"".join(kept)

    # ----- instruction dispatch -----------------------------------------------------------------------------

    def _primary(self, dxl_id: int) -> VirtualServo | None:
        for servo in self._servos:
            if servo.responsive and servo.id == dxl_id:
                return servo
        return None

    def _shadows(self, dxl_id: int) -> list[VirtualServo]:
        """Servos that execute (silently) what is addressed to ``dxl_id`` through their Secondary ID."""
        if dxl_id > p2.MAX_ID:
            return []
        return [s for s in self._servos if s.responsive and s.secondary_id == dxl_id and s.id != dxl_id]

    def _everyone(self) -> list[VirtualServo]:
        return sorted((s for s in self._servos if s.responsive), key=lambda s: s.id)

    @staticmethod
    def _status(servo: VirtualServo, error: int = 0, params: bytes = b"") -> bytes:
        return p2.build_status(servo.id, servo.error_byte(error), params)

    def _reply(self, servo: VirtualServo, error: int = 0, params: bytes = b"", level: int = 2) -> list[bytes]:
        """The status packet, if the servo's Status Return Level is at least ``level``."""
        return [self._status(servo, error, params)] if servo.status_return_level >= level else []

    def _dispatch(self, packet: p2.Packet) -> list[bytes]:
        """Carry out one instruction packet; return the status packets to send, in order."""
        primary = self._primary(packet.dxl_id)
        if not packet.crc_ok:
            return self._reply(primary, CRC_ERROR) if primary else []
        handler = self._HANDLERS.get(packet.instruction)
        if handler is None:
            return self._reply(primary, INSTRUCTION_ERROR) if primary else []
        return handler(self, packet, primary)

    def _ping(self, packet: p2.Packet, primary: VirtualServo | None) -> list[bytes]:
        targets = self._everyone() if packet.dxl_id == p2.BROADCAST_ID else [primary] if primary else []
        return [self._status(s, 0, s.ping_params()) for s in targets]

    def _read(self, packet: p2.Packet, primary: VirtualServo | None) -> list[bytes]:
        if primary is None:
            return []
        if len(packet.params) != 4:
            return self._reply(primary, INSTRUCTION_ERROR, level=1)
        address, length = _word(packet.params, 0), _word(packet.params, 2)
        error, data = primary.read(address, length)
        return self._reply(primary, error, data, level=1)

    def _write(self, packet: p2.Packet, primary: VirtualServo | None, registered: bool = False) -> list[bytes]:
        if len(packet.params) < 3:
            return self._reply(primary, INSTRUCTION_ERROR) if primary else []
        address, data = _word(packet.params, 0), packet.params[2:]
        if packet.dxl_id == p2.BROADCAST_ID:
            for servo in self._everyone():
                (servo.reg_write if registered else servo.write)(address, data)
            return []
        for servo in self._shadows(packet.dxl_id):
            (servo.reg_write if registered else servo.write)(address, data, via_secondary=True)
        if primary is None:
            return []
        error = (primary.reg_write if registered else primary.write)(address, data)
        return self._reply(primary, error)

    def _reg_write(self, packet: p2.Packet, primary: VirtualServo | None) -> list[bytes]:
        return self._write(packet, primary, registered=True)

    def _action(self, packet: p2.Packet, primary: VirtualServo | None) -> list[bytes]:
        if packet.dxl_id == p2.BROADCAST_ID:
            for servo in self._everyone():
                servo.action()
            return []
        for servo in self._shadows(packet.dxl_id):
            servo.action()
        return self._reply(primary, primary.action()) if primary else []

    def _reboot(self, packet: p2.Packet, primary: VirtualServo | None) -> list[bytes]:
        if packet.dxl_id == p2.BROADCAST_ID:
            for servo in self._everyone():
                servo.reboot()
            return []
        replies = self._reply(primary) if primary else []
        for servo in [*self._shadows(packet.dxl_id), *([primary] if primary else [])]:
            servo.reboot()
        return replies

    def _factory_reset(self, packet: p2.Packet, primary: VirtualServo | None) -> list[bytes]:
        option = packet.params[0] if packet.params else 0xFF
        if packet.dxl_id == p2.BROADCAST_ID:
            if option != 0xFF:
                for servo in self._everyone():
                    servo.factory_reset(option)
            return []
        return self._reply(primary, primary.factory_reset(option)) if primary else []

    def _sync_read(self, packet: p2.Packet, primary: VirtualServo | None) -> list[bytes]:
        if packet.dxl_id != p2.BROADCAST_ID or len(packet.params) < 4:
            return []
        address, length = _word(packet.params, 0), _word(packet.params, 2)
        requests = [(dxl_id, address, length) for dxl_id in packet.params[4:]]
        return self._answer_reads(requests)

    def _bulk_read(self, packet: p2.Packet, primary: VirtualServo | None) -> list[bytes]:
        params = packet.params
        if packet.dxl_id != p2.BROADCAST_ID or len(params) % 5:
            return []
        requests = [(params[i], _word(params, i + 1), _word(params, i + 3)) for i in range(0, len(params), 5)]
        return self._answer_reads(requests)

    def _answer_reads(self, requests: list[tuple[int, int, int]]) -> list[bytes]:
        replies = []
        for dxl_id, address, length in requests:
            servo = self._primary(dxl_id)
            if servo is not None:
                error, data = servo.read(address, length)
                replies += self._reply(servo, error, data, level=1)
        return replies

    def _sync_write(self, packet: p2.Packet, primary: VirtualServo | None) -> list[bytes]:
        params = packet.params
        if packet.dxl_id != p2.BROADCAST_ID or len(params) < 4:
            return []
        address, length = _word(params, 0), _word(params, 2)
        step = 1 + length
        deaf = self._missing_this_sync_write()
        for i in range(4, len(params) - step + 1, step):
            self._write_entry(params[i], address, params[i + 1:i + step], deaf)
        return []

    def _bulk_write(self, packet: p2.Packet, primary: VirtualServo | None) -> list[bytes]:
        params, i = packet.params, 0
        if packet.dxl_id != p2.BROADCAST_ID:
            return []
        while i + 5 <= len(params):
            length = _word(params, i + 3)
            self._write_entry(params[i], _word(params, i + 1), params[i + 5:i + 5 + length])
            i += 5 + length
        return []

    def _write_entry(self, dxl_id: int, address: int, data: bytes, deaf: Set[VirtualServo] = frozenset()) -> None:
        """One Sync/Bulk Write entry: the addressed servo, then silently every servo shadowing that ID; servos in
        ``deaf`` did not hear the packet."""
        servo = self._primary(dxl_id)
        if servo is not None and servo not in deaf:
            servo.write(address, data)
        for shadow in self._shadows(dxl_id):
            if shadow not in deaf:
                shadow.write(address, data, via_secondary=True)

    _HANDLERS = {
        p2.PING: _ping, p2.READ: _read, p2.WRITE: _write, p2.REG_WRITE: _reg_write, p2.ACTION: _action,
        p2.FACTORY_RESET: _factory_reset, p2.REBOOT: _reboot, p2.SYNC_READ: _sync_read,
        p2.SYNC_WRITE: _sync_write, p2.BULK_READ: _bulk_read, p2.BULK_WRITE: _bulk_write,
    }


def _word(data: bytes, index: int) -> int:
    return data[index] | data[index + 1] << 8


RX200_JOINTS = {1: "waist", 2: "shoulder", 3: "shoulder_shadow", 4: "elbow", 5: "wrist_angle",
                6: "wrist_rotate", 7: "gripper"}
"""Servo ID → joint name of the RX200."""
RX200_MODELS = {1: XL430_W250, 2: XM430_W350, 3: XM430_W350, 4: XM430_W350, 5: XL430_W250, 6: XL430_W250,
                7: XL430_W250}
"""Servo ID → model number as Interbotix ships the RX200."""
_SLEEP_POSE = {1: 0.0, 2: -1.80, 4: 1.55, 5: 0.8, 6: 0.0, 7: (CLOSED_ANGLE + OPEN_ANGLE) / 2.0}
"""Joint angles (rad) the arm rests at, as read once the Interbotix drive modes are configured."""
_REVERSED_BY_INTERBOTIX = {3, 4, 5}
DRIVE_MODE_ADDRESS = 10
SHADOW_MECHANICAL_OFFSET = 6
"""Counts by which the shadow servo's horn sits off the ideal mirror of the shoulder servo's."""


def rx200_chain(clock: Clock, models: dict[int, int] | None = None) -> VirtualServoChain:
    """The seven RX200 servos (IDs 1-7) as an arm arrives from Interbotix, resting in the sleep pose.

    ``models`` overrides the model number per ID, e.g. ``{5: XM430_W350}`` for a lab arm with an XM430 wrist.
    EEPROM holds the model defaults except Drive Mode, which is already reverse (1) on IDs 3, 4 and 5 as the
    Interbotix configuration leaves it (EEPROM keeps it across power cycles); so IDs 1, 2, 4, 5, 6 read the
    sleep pose [0, −1.80, 1.55, 0.8, 0] rad from the start and the gripper reads half open; its fingers stop at
    the ends of their rails (10–54 mm between the pads). The shadow mirrors
    the shoulder with a ``SHADOW_MECHANICAL_OFFSET``-count error, so with Drive Mode 1 and Homing Offset 0 it
    reads the shoulder minus that offset, and start-up shadow calibration finds Homing Offset = −offset.
    """
    chosen = {**RX200_MODELS, **(models or {})}
    shafts = {}
    for servo_id, angle in _SLEEP_POSE.items():
        counts = position_counts(angle)
        shafts[servo_id] = COUNTS_PER_TURN - counts if servo_id in _REVERSED_BY_INTERBOTIX else counts
    mirror_total = COUNTS_PER_TURN + SHADOW_MECHANICAL_OFFSET
    shafts[3] = mirror_total - shafts[2]
    servos = [VirtualServo(i, chosen[i], shaft_position=shafts[i], name=RX200_JOINTS[i]) for i in sorted(shafts)]
    for servo in servos:
        if servo.id in _REVERSED_BY_INTERBOTIX:
            servo.write(DRIVE_MODE_ADDRESS, bytes([1]))
    couple_mirrored(servos[1], servos[2], mirror_total)
    servos[-1].set_travel(CLOSED_ANGLE, OPEN_ANGLE)  # the fingers' rails end there
    return VirtualServoChain(servos, clock)
