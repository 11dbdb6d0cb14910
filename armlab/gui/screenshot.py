"""A screenshot of the station window (``armlab --sim --screenshot FILE``): the window at the size asked for is
driven to the point to picture — initialised, asleep and calibrated, a few frames shown in the chosen view (in the
Blocks view with block detection on, its blocks announced), and with an event asked for, that event run to its
end with its result in the event panel — then saved as a PNG, and the event loop left.

Each step waits for what the window shows, looked at by a timer; nothing waits on the wall clock.
"""

from __future__ import annotations

from pathlib import Path

from PyQt6.QtCore import QObject, QSize, QTimer
from PyQt6.QtWidgets import QApplication

from armlab.errors import ArmLabError
from armlab.files import write_bytes_atomic

POLL_MS = 50
FRAMES = 5
"""Frames shown in the chosen view before the picture is taken."""


class Screenshot(QObject):
    """Drives ``window`` (a shown MainWindow) to its picture at ``size`` (W, H px) in ``view``, after running
    ``event`` ((name, level), or None), and saves it to ``path``; ``error`` says why when it could not."""

    def __init__(self, window, path, size: tuple[int, int], view: str, event: tuple[str, int] | None):
        super().__init__(window)
        self.window = window
        self.path = Path(path)
        self.size = size
        self.view = view
        self.event = event
        self.error = ""
        self._script = self._steps()
        self._waiting_for = None
        self._timer = QTimer(self)
        self._timer.timeout.connect(self._advance)

    def start(self) -> None:
        self.window.resize(*self.size)
        self._timer.start(POLL_MS)

    def _advance(self) -> None:
        """Go on with the script once what it waits for is there; leave the event loop at its end."""
        if self._waiting_for is not None and not self._waiting_for():
            return
        try:
            self._waiting_for = next(self._script)
            return
        except StopIteration:
            pass
        except ArmLabError as error:
            self.error = f"the screenshot could not be taken: {error}"
        self._timer.stop()
        QApplication.instance().quit()

    def _steps(self):
        """The script: each ``yield`` hands back what to wait for (a callable that is true once it is there)."""
        window = self.window
        if window.size() != QSize(*self.size):
            minimum = window.minimumSize()
            raise ArmLabError(f"the window cannot be {self.size[0]}×{self.size[1]}: it needs at least "
                              f"{minimum.width()}×{minimum.height()}")
        yield from self._routine("initialising", window.initialize_arm)
        yield from self._routine("going to sleep", window.sleep_arm)  # out of the camera's way
        yield from self._routine("calibrating", window.calibrate)
        yield from self._show_view()
        if self.event:
            name, level = self.event
            window.start_event(name)
            if not window.event_panel.running:
                raise ArmLabError(f"the event did not start: {window.status_label.text()}")
            yield lambda: window.event_files is not None
        write_bytes_atomic(self.path, window.picture())

    def _routine(self, what: str, press):
        """Press a button whose routine must end well."""
        machine = self.window.machine
        press()
        yield lambda: not machine.busy
        if not machine.outcome.ok:
            raise ArmLabError(f"{what} failed: {machine.status}")

    def _show_view(self):
        window = self.window
        blocks_before = window.detection.latest.blocks_frame
        if self.view == "Blocks":
            window.buttons["Detect blocks"].setChecked(True)
        else:
            window.set_view(self.view)
        shown = window.frames_shown
        yield lambda: window.frames_shown >= shown + FRAMES and (
            self.view != "Blocks" or window.detection.latest.blocks_frame > blocks_before
            or bool(window.detection.latest.error))
        if self.view == "Blocks" and window.detection.latest.blocks is None:
            raise ArmLabError(window.detection.latest.error)
        shown = window.frames_shown
        yield lambda: window.frames_shown >= shown + 1
