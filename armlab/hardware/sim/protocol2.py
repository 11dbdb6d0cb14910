"""Dynamixel Protocol 2.0 framing: CRC-16, byte stuffing, packet building and a streaming packet parser.

Packet layout: ``FF FF FD 00 | ID | LEN_L LEN_H | INST | P1 … Pn | CRC_L CRC_H`` with LEN = n + 3. A status
packet is an ordinary packet whose instruction is 0x55 and whose first parameter is the error byte. Any
``FF FF FD`` from INST to the last parameter is stuffed to ``FF FF FD FD``; LEN and the CRC (polynomial 0x8005,
initial value 0, MSB first, sent low byte first) cover the stuffed bytes.
"""

from __future__ import annotations

from dataclasses import dataclass

HEADER = b"\xff\xff\xfd\x00"
BROADCAST_ID = 0xFE
MAX_ID = 0xFC

PING = 0x01
READ = 0x02
WRITE = 0x03
REG_WRITE = 0x04
ACTION = 0x05
FACTORY_RESET = 0x06
REBOOT = 0x08
STATUS = 0x55
SYNC_READ = 0x82
SYNC_WRITE = 0x83
BULK_READ = 0x92
BULK_WRITE = 0x93

MAX_LENGTH = 1024
"""Largest LEN field accepted; a header claiming more is treated as noise."""


def _crc_table() -> list[int]:
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) if crc & 0x8000 else crc << 1
        table.append(crc & 0xFFFF)
    return table


_CRC_TABLE = _crc_table()


def crc16(data: bytes) -> int:
    """CRC-16 of ``data`` as Protocol 2.0 computes it (poly 0x8005, init 0, no reflection, no final XOR)."""
    crc = 0
    for byte in data:
        crc = ((crc << 8) ^ _CRC_TABLE[((crc >> 8) ^ byte) & 0xFF]) & 0xFFFF
    return crc


def stuff(body: bytes) -> bytes:
    """Insert 0xFD after every ``FF FF FD`` in ``body`` (instruction + parameters)."""
    return body.replace(b"\xff\xff\xfd", b"\xff\xff\xfd\xfd")


def unstuff(body: bytes) -> bytes:
    """Remove the stuffing ``stuff`` added."""
    return body.replace(b"\xff\xff\xfd\xfd", b"\xff\xff\xfd")


def build_packet(dxl_id: int, instruction: int, params: bytes = b"") -> bytes:
    """A complete packet (header, stuffed body, CRC) for ``instruction`` with ``params`` sent to/from ``dxl_id``."""
    body = stuff(bytes([instruction]) + bytes(params))
    length = len(body) + 2
    head = HEADER + bytes([dxl_id, length & 0xFF, length >> 8])
    crc = crc16(head + body)
    return head + body + bytes([crc & 0xFF, crc >> 8])


def build_status(dxl_id: int, error: int, params: bytes = b"") -> bytes:
    """A status packet from servo ``dxl_id`` with error byte ``error`` and the given parameters."""
    return build_packet(dxl_id, STATUS, bytes([error]) + bytes(params))


@dataclass(frozen=True)
class Packet:
    """One received packet: ``params`` are unstuffed; ``crc_ok`` is False when the checksum did not match."""

    dxl_id: int
    instruction: int
    params: bytes
    crc_ok: bool = True


class PacketParser:
    """Turns a byte stream into packets; keeps partial packets between ``feed`` calls and skips noise."""

    def __init__(self) -> None:
        self._buffer = bytearray()

    @property
    def pending(self) -> bool:
        """True while part of a packet is waiting for more bytes."""
        return bool(self._buffer)

    def clear(self) -> None:
        """Forget a partial packet (the bus went quiet in the middle of it)."""
        self._buffer.clear()

    def feed(self, data: bytes) -> list[Packet]:
        """Append ``data`` and return every packet it completes, in arrival order."""
        self._buffer += data
        packets = []
        while True:
            start = self._find_header()
            if start < 0:
                return packets
            del self._buffer[:start]
            if len(self._buffer) < 7:
                return packets
            length = self._buffer[5] | self._buffer[6] << 8
            if length < 3 or length > MAX_LENGTH:
                del self._buffer[:1]
                continue
            total = 7 + length
            if len(self._buffer) < total:
                return packets
            raw = bytes(self._buffer[:total])
            del self._buffer[:total]
            crc_ok = crc16(raw[:-2]) == (raw[-2] | raw[-1] << 8)
            body = unstuff(raw[7:-2])
            packets.append(Packet(raw[4], body[0] if body else 0, body[1:], crc_ok))

    def _find_header(self) -> int:
        """Index of the next ``FF FF FD 00`` in the buffer, keeping a possible partial header at the end."""
        index = self._buffer.find(HEADER)
        if index >= 0:
            return index
        keep = 0
        for n in (3, 2, 1):
            if self._buffer.endswith(HEADER[:n]):
                keep = n
                break
        del self._buffer[: len(self._buffer) - keep]
        return -1
