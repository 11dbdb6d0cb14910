"""``armlab install-launcher``: a freedesktop desktop entry for the station in the applications menu and on the
desktop, with the icon from ``resources/``.

The entry's Exec line runs the project's ``start`` script with ``--from-launcher`` when the project has one (it
sets up the environment on first use, logs to the user's cache folder and shows desktop notices, since a
launcher has no terminal: see ``tools/launcher-feedback.sh``), else this environment's ``armlab`` command, by the
absolute path found at install time.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from armlab.files import write_bytes_atomic

ENTRY_NAME = "armlab-station.desktop"
PROJECT = Path(__file__).resolve().parents[2]
TEMPLATE = PROJECT / "resources" / "armlab.desktop.in"
ICON = PROJECT / "resources" / "armlab.svg"


def exec_quote(argument: str) -> str:
    """One Exec-line argument, quoted as the Desktop Entry spec asks (then escaped as a string value)."""
    if not any(c in argument for c in ' \t\n"\'\\><~|&;$*?#()`%'):
        return argument
    quoted = "".join("\\" + c if c in '"`$\\' else c for c in argument).replace("%", "%%")
    return '"' + quoted.replace("\\", "\\\\") + '"'


def station_command() -> list[str]:
    """The command that starts the station on this machine (absolute paths)."""
    start = PROJECT / "start"
    if start.is_file() and os.access(start, os.X_OK):
        return [str(start), "--from-launcher"]
    return [str(Path(sys.executable).with_name("armlab"))]


def desktop_entry(command: list[str], icon: Path) -> str:
    """The text of the desktop entry for ``command`` with ``icon``."""
    text = TEMPLATE.read_text()
    return text.replace("@EXEC@", " ".join(exec_quote(a) for a in command)).replace("@ICON@", str(icon))


def default_desktop_dir() -> Path:
    from PyQt6.QtCore import QStandardPaths

    found = QStandardPaths.writableLocation(QStandardPaths.StandardLocation.DesktopLocation)
    return Path(found) if found else Path.home() / "Desktop"


def install_launcher(applications_dir=None, desktop_dir=None) -> list[Path]:
    """Write the entry into the applications folder and the desktop folder; returns the files written."""
    applications = Path(applications_dir) if applications_dir else Path.home() / ".local/share/applications"
    desktop = Path(desktop_dir) if desktop_dir else default_desktop_dir()
    data = desktop_entry(station_command(), ICON).encode()
    written = []
    for folder in (applications, desktop):
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / ENTRY_NAME
        write_bytes_atomic(path, data)
        path.chmod(0o755)
        written.append(path)
    _trust(written[-1])
    return written


def _trust(path: Path) -> None:
    """Mark a desktop-folder launcher as trusted where GNOME asks for it (best effort)."""
    gio = shutil.which("gio")
    if gio:
        subprocess.run([gio, "set", str(path), "metadata::trusted", "true"], capture_output=True, check=False)
