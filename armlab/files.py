"""Atomic saving for everything the station writes (calibrations, waypoints, frames, settings).

A file is written to a new hidden name in the same folder, flushed to disk and moved over the target with
``os.replace``, so a reader or a crash never leaves half a file behind. A folder that must change as one unit (a
frame folder) is filled as a new hidden folder beside its target and swapped in (``write_folder_atomic``).
Files and folders are created with mode 0666 / 0777 less the user's umask, as ``open()`` and ``mkdir`` make
them.
"""

from __future__ import annotations

import errno
import os
import secrets
import shutil
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from armlab.json_output import json_text

UNIQUE_NAME_TRIES = 16


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> None:
    """Replace ``path`` with ``data`` atomically (the folder is created if needed)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _new_sibling(path, ".tmp", _create_file)
    try:
        with open(tmp, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_json_atomic(path: str | os.PathLike, document) -> None:
    """Replace ``path`` with ``document`` as indented strict JSON, atomically; ArmLabError naming the field, and
    nothing written, when a number in it is not finite (``json_output.json_text``)."""
    write_bytes_atomic(path, json_text(document).encode())


@contextmanager
def write_folder_atomic(target: str | os.PathLike, only_into_empty: bool = False) -> Iterator[Path]:
    """Yield a new, empty hidden folder beside ``target`` to fill; when the ``with`` block ends normally it takes
    ``target``'s place as one unit (an existing ``target`` is renamed aside, the new folder renamed in, the old one
    removed), so a reader finds the old folder or the new one, never a mix. With ``only_into_empty`` a ``target``
    holding anything is left alone and OSError (ENOTEMPTY) raised instead. If the block raises, the new folder is
    removed and ``target`` is left as it was. The folder holding ``target`` is created if needed."""
    target = Path(os.path.abspath(target))  # "out/." and "." name their folder too
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = _new_sibling(target, ".partial", _create_folder)
    try:
        yield staging
        _swap_in(staging, target, only_into_empty)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise


def _swap_in(staging: Path, target: Path, only_into_empty: bool) -> None:
    try:
        os.rename(staging, target)  # target absent or an empty folder
        return
    except OSError as error:
        if only_into_empty or error.errno not in (errno.ENOTEMPTY, errno.EEXIST):
            raise
    aside = _new_sibling(target, ".old", _create_folder)
    try:
        os.rename(target, aside)  # over the empty folder that reserved the name
    except BaseException:
        aside.rmdir()
        raise
    try:
        os.rename(staging, target)
    except BaseException:
        os.rename(aside, target)
        raise
    shutil.rmtree(aside, ignore_errors=True)


def _create_file(path: Path) -> None:
    os.close(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))


def _create_folder(path: Path) -> None:
    os.mkdir(path, 0o777)


def _new_sibling(path: Path, suffix: str, create: Callable[[Path], None]) -> Path:
    """A hidden name beside ``path`` that did not exist, made to exist by ``create(name)``."""
    for _ in range(UNIQUE_NAME_TRIES):
        candidate = path.with_name(f".{path.name}.{secrets.token_hex(4)}{suffix}")
        try:
            create(candidate)
        except FileExistsError:
            continue
        return candidate
    raise FileExistsError(f"no free temporary name beside {path}")
