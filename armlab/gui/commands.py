"""Bookkeeping between the GUI and work running elsewhere, without Qt: ``Watch`` turns finished arm commands
and background jobs into status messages (once what they set going, such as the gripper's fingers, has come to
rest); ``DirectControl`` sends slider moves to the arm, only the newest one while the previous is still queued.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass

import numpy as np

from armlab.errors import ArmLabError

log = logging.getLogger(__name__)


@dataclass
class _Watched:
    what: str
    task: object
    on_success: Callable[[object], str]
    settled: Callable[[], bool]


class Watch:
    """Arm ``Command``s and ``Future``s being waited for; ``poll()`` returns a message for each one finished."""

    def __init__(self):
        self._items: list[_Watched] = []

    def add(self, what: str, task, on_success: Callable[[object], str],
            settled: Callable[[], bool] = lambda: True) -> None:
        """Watch ``task``; when it has succeeded and ``settled()`` is true (what it started has come to rest)
        ``on_success(result)`` gives the message, when it fails the message is "``what`` failed: reason"."""
        self._items.append(_Watched(what, task, on_success, settled))

    @property
    def pending(self) -> int:
        return len(self._items)

    def poll(self) -> list[str]:
        messages, waiting = [], []
        for item in self._items:
            outcome = _outcome(item)
            if outcome is None:
                waiting.append(item)
            else:
                messages.append(outcome)
        self._items = waiting
        return messages


def _outcome(item: _Watched) -> str | None:
    task = item.task
    if isinstance(task, Future):
        if not task.done():
            return None
        error = task.exception()
        if error is None:
            return item.on_success(task.result()) if item.settled() else None
        if not isinstance(error, ArmLabError):
            log.error("%s failed", item.what, exc_info=error)
        return f"{item.what} failed: {error}"
    if not task.done:
        return None
    if task.error:
        return f"{item.what} failed: {task.error}"
    return item.on_success(task.result) if item.settled() else None


class DirectControl:
    """Slider moves for the arm: ``request(q, moving_time, accel_time)`` keeps only the newest target; ``poll()``
    sends it once the previous move has left the queue and returns a message if a move was refused."""

    def __init__(self, control):
        self.control = control
        self._wanted: tuple[np.ndarray, float, float] | None = None
        self._sent = None

    def request(self, q, moving_time: float, accel_time: float) -> None:
        self._wanted = (np.asarray(q, float), float(moving_time), float(accel_time))
        self.poll()

    def poll(self) -> str:
        message = ""
        if self._sent is not None:
            if not self._sent.done:
                return ""
            if self._sent.error:
                message = f"Direct control move refused: {self._sent.error}"
            self._sent = None
        if self._wanted is not None:
            q, moving_time, accel_time = self._wanted
            self._wanted = None
            self._sent = self.control.move(q, moving_time, min(accel_time, moving_time / 2))
        return message
