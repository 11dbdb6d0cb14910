"""The arm-control thread: commands to the arm run in order on their own thread; e-stop overtakes them.

Callers (the state machine, the GUI) never wait on the serial bus: ``submit`` queues a command and returns a
``Command`` whose ``done``/``error`` they can poll. ``estop`` empties the queue and e-stops the arm at once: the
driver's torque-off broadcast takes the bus ahead of routine traffic (from the calling thread, or from the
driver's e-stop thread when the caller must not wait), and the driver's state thread gets every servo's
confirmation.
"""

from __future__ import annotations

import logging
import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

from armlab.errors import ArmLabError

log = logging.getLogger(__name__)


@dataclass
class Command:
    """One queued arm command: its name, and once run, ``done`` with ``error`` (a message) or ``result``;
    ``_event`` (an event of the arm's clock; a real-time one by default) is set when it is done."""

    name: str
    action: Callable[[], object]
    done: bool = False
    error: str = ""
    result: object = None
    _event: object = field(default_factory=threading.Event, repr=False)

    @property
    def ok(self) -> bool:
        return self.done and not self.error

    def wait(self, timeout: float | None = None) -> bool:
        """Block until the command has run, ``timeout`` in clock seconds (for headless tools and tests; the GUI
        polls ``done``)."""
        return self._event.wait(timeout)

    def _finish(self, error: str = "", result=None) -> None:
        self.error, self.result, self.done = error, result, True
        self._event.set()


class ArmControl:
    """Owns the arm driver's command side: a worker thread executing queued commands in order."""

    def __init__(self, arm):
        self.arm = arm
        self._clock = arm.clock
        self._queue: deque[Command | None] = deque()
        self._queued = self._clock.condition()
        self._thread = self._clock.thread(self._run, "arm-control")
        self._thread.start()

    def submit(self, name: str, action: Callable[[], object]) -> Command:
        """Queue ``action`` (a call on the arm); returns its Command at once."""
        command = Command(name, action, _event=self._clock.event())
        self._put(command)
        return command

    def _put(self, item: Command | None) -> None:
        with self._queued:
            self._queue.append(item)
            self._queued.notify()

    def move(self, q, moving_time: float, accel_time: float) -> Command:
        return self.submit("move", lambda: self.arm.set_positions(q, moving_time, accel_time))

    def torque(self, on: bool) -> Command:
        """Torque on (ending an e-stop) or off. A torque on is cancelled if an e-stop comes after this call, even
        once the worker has taken it up."""
        if not on:
            return self.submit("torque off", self.arm.torque_off)
        estops_seen = self.arm.estop_count
        return self.submit("torque on", lambda: self.arm.torque_on(estops_seen))

    def gripper_open(self, pressure: float = 0.5) -> Command:
        return self.submit("open gripper", lambda: self.arm.gripper_open(pressure))

    def gripper_close(self, pressure: float = 0.5) -> Command:
        return self.submit("close gripper", lambda: self.arm.gripper_close(pressure))

    def estop(self, *, wait: bool = True) -> None:
        """Drop every queued command and e-stop the arm; never raises. The torque-off broadcast goes out from
        this thread, or with ``wait=False`` from the driver's e-stop thread, so that this does not wait for the
        bus at all; the servos' confirmations follow in the background (``arm.estop_status``)."""
        self._drain("cancelled by the emergency stop")
        self.arm.estop(wait=wait)

    def cancel_pending(self, reason: str) -> None:
        """Drop the commands not yet started (they finish with ``reason`` as their error)."""
        self._drain(reason)

    def close(self) -> None:
        """Stop the worker after the commands already queued."""
        self._put(None)
        self._thread.join(timeout=5.0)

    def _drain(self, reason: str) -> None:
        with self._queued:
            dropped = [command for command in self._queue if command is not None]
            stopping = None in self._queue
            self._queue.clear()
            if stopping:
                self._queue.append(None)
        for command in dropped:
            command._finish(error=reason)

    def _run(self) -> None:
        while True:
            with self._queued:
                self._queued.wait_for(lambda: bool(self._queue))
                command = self._queue.popleft()
            if command is None:
                return
            try:
                command._finish(result=command.action())
            except ArmLabError as error:
                command._finish(error=str(error))
            except Exception as error:  # a worker must never die: report and go on
                log.exception("arm command %s failed", command.name)
                command._finish(error=f"{command.name} failed unexpectedly: {error}")
