"""Step routines: long behaviours written as generators that the state machine advances one step at a time.

A routine ``yield``s a ``Wait`` whenever it has to wait (for time to pass, for an arm command to run, for the
arm to arrive); the state machine checks the wait on every tick and resumes the routine when it is over. No
step blocks, so an e-stop is honoured within one tick, and the same routines run headless
(``StateMachine.run``). A routine reports progress by yielding ``Say(text)``, which waits for nothing. It ends
by returning a status message, or raises an ``ArmLabError`` whose message the user sees.
"""

from __future__ import annotations

from collections.abc import Callable, Generator
from dataclasses import dataclass

import numpy as np

from armlab.errors import ArmLabError


class RoutineError(ArmLabError):
    """A routine could not go on (a wait timed out, a command failed); the message says which and why."""


class Wait:
    """Something a routine waits for; ``over(now)`` is polled on every tick, and may raise RoutineError."""

    def over(self, now: float) -> bool:
        raise NotImplementedError


@dataclass(frozen=True)
class Say(Wait):
    """Progress to show as the status message; waits for nothing (the machine shows it and resumes at once)."""

    text: str

    def over(self, now: float) -> bool:
        return True


@dataclass
class Sleep(Wait):
    """Wait ``seconds`` of clock time (set ``until`` from ``now`` on the first poll)."""

    seconds: float
    until: float | None = None

    def over(self, now: float) -> bool:
        if self.until is None:
            self.until = now + self.seconds
        return now >= self.until


@dataclass
class Until(Wait):
    """Wait until ``condition()`` is true; after ``timeout`` s raise RoutineError("``what`` timed out …")."""

    condition: Callable[[], bool]
    timeout: float
    what: str
    deadline: float | None = None

    def over(self, now: float) -> bool:
        if self.deadline is None:
            self.deadline = now + self.timeout
        if self.condition():
            return True
        if now > self.deadline:
            raise RoutineError(f"{self.what} timed out after {self.timeout:.1f} s")
        return False


@dataclass
class CommandDone(Wait):
    """Wait for a queued arm command; a failed command raises RoutineError with its message."""

    command: object

    def over(self, now: float) -> bool:
        if not self.command.done:
            return False
        if self.command.error:
            raise RoutineError(self.command.error)
        return True


Routine = Generator[Wait, None, str | None]

ARRIVAL_TOLERANCE = 0.03
"""Joint error (rad) at which a move counts as arrived once its moving time has passed."""
SETTLE_TIMEOUT = 2.0
"""Extra time (s) a move may take beyond its moving time before the routine reports it."""


def move_joints(control, q, moving_time: float, accel_time: float | None = None, clock=None) -> Routine:
    """Command a joint move and wait until the arm is there (all joints within 0.03 rad) or report it."""
    accel = moving_time / 4 if accel_time is None else accel_time
    command = control.move(np.asarray(q, dtype=float), moving_time, accel)
    yield CommandDone(command)
    yield Sleep(moving_time * 0.9)

    def arrived() -> bool:
        state = control.arm.state
        return state is not None and float(np.max(np.abs(state.positions - q))) < ARRIVAL_TOLERANCE

    yield Until(arrived, moving_time * 0.1 + SETTLE_TIMEOUT, "the move to the target")
