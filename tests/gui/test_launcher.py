"""The desktop launcher: its entry passes desktop-file-validate, and `start --from-launcher` (no terminal) writes
everything to a log in the user's cache folder and tells the desktop, through the first notifier on PATH, when a
first set-up runs and when the start fails.

The start runs from a copy of the project's scripts with a PATH of the few tools they use, so nothing here
installs anything: the set-up's pip is a stand-in that fails as pip does, the station is the real ``armlab``.
"""

import hashlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from armlab.gui.launcher import ICON, PROJECT, desktop_entry, station_command

SCRIPT_TOOLS = ("bash", "cut", "date", "dirname", "grep", "mkdir", "sha256sum", "tail")
"""What start, tools/setup-env.sh and tools/launcher-feedback.sh run on the paths tested here."""
NOTIFIERS = ("notify-send", "zenity", "kdialog")


def executable(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    path.chmod(0o755)
    return path


@pytest.fixture
def tools(tmp_path) -> Path:
    """A folder holding the system tools the scripts need (and no dpkg-query, so no apt-get is tried)."""
    folder = tmp_path / "tools-bin"
    folder.mkdir()
    for name in SCRIPT_TOOLS:
        (folder / name).symlink_to(shutil.which(name))
    return folder


def notifiers(tmp_path, *names) -> tuple[Path, Path]:
    """A folder of desktop notifiers that append their name and arguments to a file (each argument ended by
    unit separator, each call by record separator); returns (folder, file)."""
    folder, calls = tmp_path / "notifier-bin", tmp_path / "notices"
    for name in names:
        script = f"#!/bin/sh\nprintf '%s\\037' {name} \"$@\" >>'{calls}'\nprintf '\\036' >>'{calls}'\n"
        executable(folder / name, script)
    folder.mkdir(exist_ok=True)
    return folder, calls


def test_the_desktop_entry_starts_the_start_script_from_the_launcher():
    text = desktop_entry(station_command(), ICON)
    lines = text.splitlines()
    assert f"Exec={PROJECT / 'start'} --from-launcher" in lines
    assert "Version=1.4" in lines and "Terminal=false" in lines and "Categories=Education;Robotics;" in lines


@pytest.mark.skipif(shutil.which("desktop-file-validate") is None,
                    reason="desktop-file-validate is not installed (Debian: apt-get install desktop-file-utils)")
def test_the_desktop_entry_validates_clean(tmp_path):
    entry = tmp_path / "armlab-station.desktop"
    entry.write_text(desktop_entry(station_command(), ICON))
    checked = subprocess.run(["desktop-file-validate", str(entry)], capture_output=True, text=True)
    assert (checked.returncode, checked.stdout + checked.stderr) == (0, "")


@pytest.mark.parametrize(("present", "chosen"), [(NOTIFIERS, "notify-send"), (("zenity", "kdialog"), "zenity"),
                                                 (("kdialog",), "kdialog"), ((), "")])
def test_the_first_notifier_on_path_is_chosen(tmp_path, tools, present, chosen):
    folder, _ = notifiers(tmp_path, *present)
    found = subprocess.run([shutil.which("bash"), "-c", ". tools/launcher-feedback.sh; armlab_notifier"],
                           cwd=PROJECT, env={"PATH": f"{folder}:{tools}"}, capture_output=True, text=True)
    assert (found.returncode, found.stdout.strip()) == (0, chosen)


def project_copy(tmp_path) -> Path:
    """The project's start scripts and pyproject.toml in a folder of their own."""
    root = tmp_path / "project"
    for name in ("start", "tools/setup-env.sh", "tools/launcher-feedback.sh", "pyproject.toml"):
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(PROJECT / name, root / name)
    return root


def start_from_launcher(root: Path, tmp_path, path: str, *arguments) -> subprocess.CompletedProcess:
    env = {"PATH": path, "HOME": str(tmp_path / "home"), "XDG_CACHE_HOME": str(tmp_path / "cache")}
    return subprocess.run([str(root / "start"), "--from-launcher", *arguments], env=env, capture_output=True,
                          text=True, timeout=120)


def notices(calls: Path) -> list[list[str]]:
    """The notifier calls made: [notifier, argument, …] each."""
    return [call.split("\x1f")[:-1] for call in calls.read_text().split("\x1e")[:-1]]


def test_a_failing_first_set_up_is_logged_and_announced_with_the_log(tmp_path, tools):
    root = project_copy(tmp_path)
    failing_pip = "#!/bin/sh\necho 'ERROR: No matching distribution found for pyrealsense2' >&2\nexit 1\n"
    executable(root / ".venv/bin/python", failing_pip)
    folder, calls = notifiers(tmp_path, "notify-send")
    started = start_from_launcher(root, tmp_path, f"{folder}:{tools}")
    assert started.returncode == 1 and started.stdout == started.stderr == ""
    log = tmp_path / "cache" / "ArmLab Station" / "start.log"
    text = log.read_text()
    assert "ERROR: No matching distribution found for pyrealsense2" in text
    assert text.rstrip().endswith("armlab setup: pip could not install the station (full log: .venv/setup.log)")
    setting_up, failed = notices(calls)
    assert setting_up[:3] == ["notify-send", "-a", "ArmLab Station"] and "the first start takes" in setting_up[-1]
    assert failed[:6] == ["notify-send", "-a", "ArmLab Station", "-u", "critical", "ArmLab Station could not start"]
    assert failed[-1] == ("armlab setup: pip could not install the station (full log: .venv/setup.log)\n"
                          f"The full output is in {log}")


def test_a_failing_station_is_announced_with_its_last_words_and_the_log(tmp_path, tools):
    root = project_copy(tmp_path)
    venv = root / ".venv" / "bin"
    venv.mkdir(parents=True)
    (venv / "python").symlink_to(sys.executable)
    (venv / "armlab").symlink_to(Path(sys.executable).with_name("armlab"))
    stamp = hashlib.sha256((root / "pyproject.toml").read_bytes()).hexdigest()
    (root / ".venv" / ".armlab-installed").write_text(f"runtime {stamp}\n")  # set up already: nothing to install
    folder, calls = notifiers(tmp_path, "zenity")
    started = start_from_launcher(root, tmp_path, f"{folder}:{tools}", "ik")
    assert started.returncode == 1 and started.stdout == started.stderr == ""
    log = tmp_path / "cache" / "ArmLab Station" / "start.log"
    last = "armlab: ik: the following arguments are required: X, Y, Z; see armlab ik --help"
    assert log.read_text().rstrip().endswith(last)
    (failed,) = notices(calls)
    assert failed == ["zenity", "--error", "--title=ArmLab Station could not start",
                      f"--text={last}\nThe full output is in {log}"]


def test_the_scripts_parse():
    for script in ("start", "tools/setup-env.sh", "tools/launcher-feedback.sh", "run-tests"):
        assert subprocess.run(["bash", "-n", str(PROJECT / script)]).returncode == 0, script
    assert os.access(PROJECT / "start", os.X_OK)
