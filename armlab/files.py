"""Atomic file writing for everything the station saves (calibrations, waypoints, frames, settings).

A file is written to a temporary name in the same folder, flushed to disk and moved over the target with
``os.replace``, so a reader or a crash never leaves half a file behind.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> None:
    """Replace ``path`` with ``data`` atomically (the folder is created if needed)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json_atomic(path: str | os.PathLike, document) -> None:
    """Replace ``path`` with ``document`` as indented JSON, atomically."""
    write_bytes_atomic(path, (json.dumps(document, indent=2) + "\n").encode())
