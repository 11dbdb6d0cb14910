"""Reading the files the station is given: the size is checked before anything is read, and JSON is parsed with
every number finite.

``read_limited`` refuses a file larger than the limit its caller states (with that limit in the message) from
the size the file system reports, and never reads more than the limit even if the file grows meanwhile.
``read_json`` adds parsing: ``NaN``, ``Infinity`` and numbers too large for a float (``1e999``) are refused, as is
nesting too deep to parse. A missing or unreadable file raises ``FileNotFoundError`` / ``OSError`` and a
malformed one ``ValueError``, for each loader to word; a file over its limit raises ``BadFileError``.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

from armlab.errors import BadFileError

MB = 1 << 20
"""One megabyte (MiB), the unit size limits are stated in."""


def read_limited(path: str | os.PathLike, limit_bytes: int, what: str, dir_fd: int | None = None) -> bytes:
    """The bytes of ``path`` (named ``what`` in messages, e.g. "waypoint file"); BadFileError, before reading, if
    the file holds more than ``limit_bytes``. With ``dir_fd`` the file ``path.name`` is opened in that open
    folder instead (``path`` then only names it in messages)."""
    path = Path(path)
    fd = os.open(path.name if dir_fd is not None else path, os.O_RDONLY, dir_fd=dir_fd)
    with os.fdopen(fd, "rb") as handle:
        size = os.fstat(fd).st_size
        if size <= limit_bytes:
            data = handle.read(limit_bytes + 1)
            if len(data) <= limit_bytes:
                return data
            size = len(data)  # it grew, or the file system does not tell its size
    raise BadFileError(f"{path} is {_megabytes(size)}, more than the {_megabytes(limit_bytes)} a {what} may be; "
                       "it was not loaded — check it is the right file")


def read_json(path: str | os.PathLike, limit_bytes: int, what: str, dir_fd: int | None = None):
    """The JSON document in ``path`` after ``read_limited``; ValueError for malformed JSON or a non-finite number."""
    return parse_json(read_limited(path, limit_bytes, what, dir_fd))


def parse_json(data: bytes, finite: bool = True):
    """A JSON document from bytes (UTF-8, -16 or -32), every number finite (or, without ``finite``, NaN and
    infinities let through for the caller's own checks to name); ValueError when malformed or nested too deep."""
    try:
        if not finite:
            return json.loads(data)
        return json.loads(data, parse_constant=_refuse_constant, parse_float=_finite_float)
    except RecursionError:
        raise ValueError("JSON nested too deeply") from None


def _refuse_constant(name: str):
    raise ValueError(f"{name} is not a number this station reads; write a finite number")


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"the number {text} is too large")
    return value


def _megabytes(count: int) -> str:
    return f"{count / MB:.3g} MB"
