"""PNG images checked whole before they are decoded, so a damaged or oversized file is refused by the station's own
one-line message and never reaches the decoder (libpng prints its own complaints on stderr, and allocates what a
header declares before it finds the data missing).

``png_header`` reads the size and pixel format from the first ``HEADER_BYTES`` bytes (signature and IHDR chunk).
``decode_png`` compares them with the image the caller expects, checks every chunk's CRC, that IEND ends the file
and that the IDAT chunks hold one complete zlib stream of exactly the rows the header declares, each with a valid
filter type; it then decodes, with OpenCV, a PNG rebuilt from those checked chunks alone (ancillary chunks —
text, colour profiles — are metadata the station does not use). Grey, grey-alpha, RGB and RGBA images are
read; palette and interlaced ones are refused. Every problem raises ValueError saying what is wrong.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass

import cv2
import numpy as np

from armlab.file_reading import MB

SIGNATURE = b"\x89PNG\r\n\x1a\n"
HEADER_BYTES = 33
"""Signature (8), IHDR length and type (8), IHDR data (13), IHDR CRC (4)."""
CHANNELS = {0: 1, 2: 3, 4: 2, 6: 4}
"""Channels of each colour type read: grey, RGB, grey-alpha, RGBA."""
BIT_DEPTHS = {0: (1, 2, 4, 8, 16), 2: (8, 16), 4: (8, 16), 6: (8, 16)}
COLOR_TYPE_NAMES = {0: "grey", 2: "colour", 3: "palette", 4: "grey-alpha", 6: "colour-alpha"}
MAX_FILTER_TYPE = 4
"""Row filters 0 (none) … 4 (Paeth)."""
CHUNK_OVERHEAD = 12
"""Length, type and CRC around each chunk's data."""


@dataclass(frozen=True)
class PngHeader:
    """What a PNG's IHDR chunk declares: size in pixels, bits per channel, colour type, interlace method."""

    width: int
    height: int
    bit_depth: int
    color_type: int
    interlace: int = 0

    @property
    def row_bytes(self) -> int:
        """Bytes of one unfiltered row, its filter byte not counted."""
        return (self.width * CHANNELS[self.color_type] * self.bit_depth + 7) // 8

    @property
    def raw_bytes(self) -> int:
        """Bytes of the decompressed image data: every row with its filter byte."""
        return self.height * (1 + self.row_bytes)

    def describe(self) -> str:
        return f"{self.width}×{self.height} {self.bit_depth}-bit {COLOR_TYPE_NAMES.get(self.color_type, 'unknown')}"


def png_header(data: bytes) -> PngHeader:
    """The header of a PNG from its first ``HEADER_BYTES`` bytes; ValueError when they are not a valid PNG header
    of a kind this module reads."""
    if len(data) < HEADER_BYTES or not data.startswith(SIGNATURE):
        raise ValueError("is not a PNG image (its first bytes are not a PNG header)")
    length, kind = struct.unpack(">I4s", data[8:16])
    body = data[16:29]
    if length != 13 or kind != b"IHDR" or zlib.crc32(data[12:29]) != struct.unpack(">I", data[29:33])[0]:
        raise ValueError("has a damaged PNG header")
    width, height, bit_depth, color_type, compression, filtering, interlace = struct.unpack(">IIBBBBB", body)
    header = PngHeader(width, height, bit_depth, color_type, interlace)
    if color_type not in CHANNELS:
        raise ValueError(f"is a {header.describe()} PNG; only grey and colour images without a palette are read")
    if width == 0 or height == 0 or bit_depth not in BIT_DEPTHS[color_type] or compression or filtering:
        raise ValueError("has a damaged PNG header")
    if interlace:
        raise ValueError("is an interlaced PNG; save it without interlacing")
    return header


def decode_png(data: bytes, expected: PngHeader) -> np.ndarray:
    """The pixels of the PNG ``data`` (as ``cv2.IMREAD_UNCHANGED`` gives them) once it is checked to be whole and
    to have the ``expected`` size and format; ValueError saying what is wrong otherwise."""
    header = png_header(data)
    if header != expected:
        raise ValueError(f"is a {header.describe()} PNG; expected a {expected.describe()} image")
    image = cv2.imdecode(np.frombuffer(_checked_stream(data, header), np.uint8), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise ValueError("could not be decoded")
    return image


def max_file_bytes(header: PngHeader) -> int:
    """The most bytes a PNG of this size may sensibly hold: its image data stored uncompressed in 8 kB IDAT chunks
    (the worst zlib and libpng produce), with up to 1 MB of text and colour profiles besides."""
    return header.raw_bytes + header.raw_bytes // 64 + MB


def _checked_stream(data: bytes, header: PngHeader) -> bytes:
    """A PNG of the signature, IHDR, IDAT and IEND chunks of ``data``, after checking them (module docstring)."""
    kept = [data[:HEADER_BYTES]]
    idat = []
    position = HEADER_BYTES
    while True:
        if position + 8 > len(data):
            raise ValueError("is truncated (it ends without its IEND chunk)")
        length, kind = struct.unpack(">I4s", data[position : position + 8])
        end = position + CHUNK_OVERHEAD + length
        if end > len(data):
            raise ValueError(f"is truncated (its {kind.decode('latin-1')!r} chunk is cut short)")
        chunk = data[position + 4 : end - 4]
        if zlib.crc32(chunk) != struct.unpack(">I", data[end - 4 : end])[0]:
            raise ValueError(f"is damaged (its {kind.decode('latin-1')!r} chunk fails its CRC check)")
        if kind in (b"IDAT", b"IEND"):
            kept.append(data[position:end])
        if kind == b"IEND":
            break
        if kind == b"IDAT":
            idat.append(chunk[4:])
        elif kind[:1].isupper() and kind != b"PLTE":  # a PLTE beside RGB pixels only suggests colours
            raise ValueError(f"holds a {kind.decode('latin-1')!r} chunk this station cannot read")
        position = end
    _check_image_data(b"".join(idat), header)
    return b"".join(kept)


def _check_image_data(compressed: bytes, header: PngHeader) -> None:
    inflater = zlib.decompressobj()
    try:
        raw = inflater.decompress(compressed, header.raw_bytes + 1)
    except zlib.error:
        raise ValueError("has damaged image data") from None
    if len(raw) > header.raw_bytes or inflater.unused_data:
        raise ValueError(f"holds more image data than its {header.width}×{header.height} size has room for")
    if len(raw) < header.raw_bytes or not inflater.eof:
        raise ValueError(f"holds less image data than its {header.width}×{header.height} size needs (truncated)")
    filters = np.frombuffer(raw, np.uint8)[:: 1 + header.row_bytes]
    if np.any(filters > MAX_FILTER_TYPE):
        raise ValueError("has damaged image data (an invalid row filter)")

