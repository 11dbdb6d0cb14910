"""Step routines: long behaviours written as generators that the state machine advances one step at a time.

A routine ``yield``s a ``Wait`` whenever it has to wait (for time to pass, for an arm command to run, for the
arm to arrive); the state machine checks the wait on every tick and resumes the routine when it is over. No
step blocks, so an e-stop is honoured within one tick, and the same routines run headless
(``StateMachine.run``). A routine reports progress by yielding ``Say(text)``, which waits for nothing. It ends
by returning a status message, or raises an ``ArmLabError`` (a ``RoutineError`` subclass for a failure of its
own) whose message the user sees; the state machine keeps the exception in its ``outcome``.
"""

from __future__ import annotations

from collections.abc import Callable, Generator
from dataclasses import dataclass

from armlab.errors import ArmLabError


class RoutineError(ArmLabError):
    """A routine could not go on (a wait timed out, a command failed); the message says which and why. A routine
    that fails in a way of its own raises a subclass, so its caller can tell which failure ended it."""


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
    """Wait until ``condition()`` is true; after ``timeout`` s raise ``error`` (a RoutineError subclass, RoutineError
    itself by default) with the message "``what`` timed out …"."""

    condition: Callable[[], bool]
    timeout: float
    what: str
    error: type[RoutineError] = RoutineError
    deadline: float | None = None

    def over(self, now: float) -> bool:
        if self.deadline is None:
            self.deadline = now + self.timeout
        if self.condition():
            return True
        if now > self.deadline:
            raise self.error(f"{self.what} timed out after {self.timeout:.1f} s")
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
