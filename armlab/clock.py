"""Clocks: everything in the station that waits, measures time or runs a thread of its own takes one.

``WallClock`` is real time with the standard threads and locks: what a real arm and camera run on. The built-in
workcell runs on a ``sim_clock.SimClock``, whose time moves only when every simulated thread waits, so the same
code gives the same run on any computer. Code that is to run on both waits only through its clock: ``sleep``,
``wait_readable``, and the clock's ``condition``, ``lock``, ``event``, ``thread`` and ``executor``. Times are in
seconds of the clock.
"""

from __future__ import annotations

import select
import threading
import time
from collections.abc import Callable, Iterable
from concurrent.futures import Executor, ThreadPoolExecutor
from typing import Protocol


class Clock(Protocol):
    """Something that tells the time (s), can wait, and makes the threads and locks that wait on it;
    ``simulated`` is True for the simulated workcell's clock, ``speed`` is the most clock seconds that pass per
    real second (1 for real time, infinite for an unpaced simulation)."""

    simulated: bool

    @property
    def speed(self) -> float: ...

    def now(self) -> float: ...

    def sleep(self, seconds: float) -> None: ...

    def wait_readable(self, fds: Iterable[int], timeout: float | None = None) -> list[int]: ...

    def thread(self, target: Callable[[], object], name: str): ...

    def condition(self): ...

    def lock(self): ...

    def event(self): ...

    def leave(self) -> None: ...

    def executor(self, workers: int, name: str) -> Executor: ...

    def link_pty(self, master: int, slave: int) -> None: ...

    def unlink_pty(self, master: int) -> None: ...

    def sent(self, fd: int, count: int) -> None: ...

    def received(self, fd: int, count: int) -> None: ...


class WallClock:
    """Real time: ``time.monotonic``, ``time.sleep``, ``select`` and the ``threading`` primitives."""

    speed = 1.0
    simulated = False

    def now(self) -> float:
        return time.monotonic()

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            time.sleep(seconds)

    def wait_readable(self, fds: Iterable[int], timeout: float | None = None) -> list[int]:
        return select.select(list(fds), [], [], None if timeout is None else max(timeout, 0.0))[0]

    def thread(self, target: Callable[[], object], name: str) -> threading.Thread:
        return threading.Thread(target=target, name=name, daemon=True)

    def condition(self) -> threading.Condition:
        return threading.Condition()

    def lock(self) -> threading.Lock:
        return threading.Lock()

    def event(self) -> threading.Event:
        return threading.Event()

    def leave(self) -> None:
        """Real time holds no thread back: every thread is already an ordinary one."""

    def executor(self, workers: int, name: str) -> ThreadPoolExecutor:
        return ThreadPoolExecutor(workers, thread_name_prefix=name)

    def link_pty(self, master: int, slave: int) -> None:
        """Bytes through a pty need no accounting in real time."""

    def unlink_pty(self, master: int) -> None:
        """See ``link_pty``."""

    def sent(self, fd: int, count: int) -> None:
        """See ``link_pty``."""

    def received(self, fd: int, count: int) -> None:
        """See ``link_pty``."""
