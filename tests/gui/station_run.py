"""Running the real ``armlab`` command line in the test's process with a script acting in its window's event
loop: ``run_window(qapp, argv, script)``."""

import sys

from PyQt6.QtCore import QTimer

from armlab.cli.main import main
from armlab.gui.main_window import MainWindow

POLL_MS = 20


class _Script:
    """Runs ``script(window)`` (a generator yielding callables that are true once what it waits for is there)
    on the first shown MainWindow; a failure closes the window, so that the command returns, and is kept."""

    def __init__(self, qapp, script):
        self.qapp, self.script = qapp, script
        self.window = None
        self.error: BaseException | None = None
        self._steps, self._waiting_for = None, None
        self.timer = QTimer()
        self.timer.timeout.connect(self._poll)

    def _poll(self) -> None:
        if self._steps is None:
            shown = [w for w in self.qapp.topLevelWidgets() if isinstance(w, MainWindow) and w.isVisible()]
            if not shown:
                return
            self.window, self._steps = shown[0], self.script(shown[0])
        if self._waiting_for is not None and not self._waiting_for():
            return
        try:
            self._waiting_for = next(self._steps)
        except StopIteration:
            self.timer.stop()
        except BaseException as error:  # the test's failure: end the command, report it after
            self.error = error
            self.timer.stop()
            self.window.close()


def run_window(qapp, argv, script):
    """``armlab ARGV``'s exit status and its window, ``script`` having acted in it."""
    runner = _Script(qapp, script)
    runner.timer.start(POLL_MS)
    excepthook = sys.excepthook
    try:
        status = main([str(a) for a in argv])
    finally:
        runner.timer.stop()
        sys.excepthook = excepthook  # the station's own hook logs what pytest-qt must see
        # An application whose exec() ended with quit() refuses every nested event loop (a message box, a test's
        # wait) until it runs again: one empty run leaves it working for the tests that follow.
        QTimer.singleShot(0, qapp.quit)
        qapp.exec()
    if runner.error is not None:
        raise runner.error
    return status, runner.window
