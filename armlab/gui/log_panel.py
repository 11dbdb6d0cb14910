"""The log panel: the station's log records (logger ``armlab``, INFO and above) as lines of text, delivered to
the GUI thread through a queued signal whichever thread logged them."""

from __future__ import annotations

import logging

from PyQt6.QtCore import QObject, pyqtSignal
from PyQt6.QtWidgets import QPlainTextEdit

MAX_LINES = 2000
FORMAT = "%(asctime)s %(levelname)-7s %(message)s"


class _Emitter(QObject):
    line = pyqtSignal(str)


class QtLogHandler(logging.Handler):
    """A logging handler that sends each formatted record (first line only) as a signal."""

    def __init__(self):
        super().__init__(logging.INFO)
        self.emitter = _Emitter()
        self.setFormatter(logging.Formatter(FORMAT, "%H:%M:%S"))

    def emit(self, record: logging.LogRecord) -> None:
        try:
            self.emitter.line.emit(self.format(record).splitlines()[0])
        except Exception:
            self.handleError(record)


class LogPanel(QPlainTextEdit):
    """Read-only text of the log, newest line last; attaches its handler to ``logger`` until ``detach()``."""

    def __init__(self, logger: logging.Logger, parent=None):
        super().__init__(parent)
        self.setReadOnly(True)
        self.setMaximumBlockCount(MAX_LINES)
        self.logger = logger
        self.handler = QtLogHandler()
        self.handler.emitter.line.connect(self.appendPlainText)
        logger.addHandler(self.handler)
        if logger.getEffectiveLevel() > logging.INFO:
            logger.setLevel(logging.INFO)

    def detach(self) -> None:
        self.logger.removeHandler(self.handler)
