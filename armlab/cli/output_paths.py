"""Checks of where a command is asked to write, made before it does any work: a file where a folder is given,
an extension the command cannot write, a folder that does not exist or cannot be written to.

Each check raises ArmLabError with one line naming the option, the path and what to do; nothing is created.
"""

from __future__ import annotations

import os
from pathlib import Path

from armlab.errors import ArmLabError


def _refuse(option: str, path: Path, reason: str) -> ArmLabError:
    return ArmLabError(f"cannot write {option} {path}: {reason}")


def _check_writable_folder(option: str, path: Path, folder: Path) -> None:
    """``folder`` (where ``path`` goes) must exist, be a folder and be writable."""
    if not folder.exists():
        raise _refuse(option, path, f"the folder {folder} does not exist; create it or choose another place")
    if not folder.is_dir():
        raise _refuse(option, path, f"{folder} is a file, not a folder; choose another place")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise _refuse(option, path, f"the folder {folder} is not writable; choose a folder you can write to")


def output_file(path: str | os.PathLike, extensions: tuple[str, ...], option: str) -> Path:
    """``path`` as a file ``option`` may write (new or replaced): not a folder, ending in one of ``extensions``
    (lower case, with the dot; any case accepted), in an existing writable folder."""
    path = Path(path)
    endings = extensions[0] if len(extensions) == 1 else f"{', '.join(extensions[:-1])} or {extensions[-1]}"
    if path.is_dir():
        raise _refuse(option, path, f"it is a folder; give a file name ending in {endings}")
    if path.suffix.lower() not in extensions:
        shown = f"unknown extension {path.suffix!r}" if path.suffix else "no extension"
        raise _refuse(option, path, f"{shown}; give a file name ending in {endings}")
    _check_writable_folder(option, path, path.parent)
    return path


def output_folder(path: str | os.PathLike, option: str) -> Path:
    """``path`` as a folder ``option`` may write into: an existing writable folder, or a new one inside one."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise _refuse(option, path, "it is a file; give a folder")
    if path.is_dir():
        _check_writable_folder(option, path, path)
    else:
        _check_writable_folder(option, path, path.parent)
    return path
