"""Simulated time for the built-in workcell: time moves only while every simulated thread waits, and one of them
runs at a time, so a run's outcome depends on its seed and not on how fast or how busy the computer is (s).

The threads that take part — the thread that made the clock, and every thread started with ``thread`` (the
workcell's physics, the virtual servo chain, the arm driver's threads, the camera, the station's job workers) —
are *participants*. One participant runs at a time; the others wait in the clock: asleep until a time, on one of
its conditions (``condition``, ``lock``, ``event``, a thread's end), or for a file descriptor to become readable.
When the running one waits, the next participant ready to run goes on, in the order they became ready; when
none is, time moves to the earliest deadline and whoever waits for it goes on, in the order they began to wait.
A participant must block only through the clock; a thread that is not one (the GUI's, or the creator after
``leave``) may use everything too, and simply does not hold time back.

Bytes written into a linked pseudo-terminal (``link_pty``: the virtual servo chain's) are followed: a
participant only runs once every byte written before has arrived at the other end, and time does not move while
bytes are under way. So a servo's reply is never late in simulated time, and ``in_waiting`` reads the same on
every run.

``pace`` ties simulated time to the wall: at most ``pace`` simulated seconds per real second (1 shows the arm
at real speed); None runs as fast as the computer goes.
"""

from __future__ import annotations

import array
import fcntl
import heapq
import itertools
import logging
import os
import select
import termios
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable
from concurrent.futures import Future
from dataclasses import dataclass, field

log = logging.getLogger(__name__)

POLL_S = 0.005
"""Real seconds between checks when a thread that is not a participant waits, or while the clock keeps pace."""
ARRIVAL_POLL_S = 0.0001
"""Real seconds between looks at bytes under way through a linked pty (they arrive within microseconds)."""
DELIVERY_WAIT_S = 10.0
"""Real seconds the clock waits for written bytes to arrive before it stops counting on them (and says so): the
kernel passes bytes through a pty in a worker of its own, which on a machine loaded with CPU-bound processes can
take over a second."""
STALL_REPORT_S = 10.0
"""Real seconds with every participant waiting for nothing that can come before the clock reports a stall."""


@dataclass(eq=False)
class _Participant:
    """A thread taking part in simulated time, and what it waits for while it waits."""

    name: str
    wake: threading.Semaphore = field(default_factory=lambda: threading.Semaphore(0))
    state: str = "ready"
    """``running`` (it holds the simulation), ``ready`` (its turn will come) or ``waiting``."""
    token: int = -1
    """Sequence number of its present wait; entries of earlier waits in the clock's queues are stale."""
    deadline: float | None = None
    fds: tuple[int, ...] = ()
    condition: _Condition | None = None
    timed_out: bool = False
    what: str = ""


@dataclass(eq=False)
class _Flow:
    """Bytes one way through a linked pty: written, taken by the reader, and the fd where they become readable."""

    probe: int
    written: int = 0
    taken: int = 0

    def under_way(self) -> int:
        """Bytes written that the reader can neither read yet nor has read."""
        waiting = array.array("i", [0])
        try:
            fcntl.ioctl(self.probe, termios.FIONREAD, waiting)
        except OSError:
            return 0
        return self.written - self.taken - waiting[0]


@dataclass(eq=False)
class _PtyLink:
    """A pseudo-terminal whose master end ``master`` is read and written in this process, and the device number
    of its slave end (every fd opened on the slave path shares it)."""

    master: int
    slave_device: int
    to_master: _Flow
    to_slave: _Flow


class SimClock:
    """Simulated time (s, from 0) shared by the workcell, the arm driver and the camera; see the module docstring.

    The thread that makes the clock is a participant and runs; ``leave`` makes it an ordinary thread.
    """

    simulated = True

    def __init__(self, pace: float | None = None):
        if pace is not None and pace <= 0:
            raise ValueError(f"clock pace must be positive or None, got {pace}")
        self._lock = threading.Lock()
        self._kick = threading.Condition(self._lock)
        self._local = threading.local()
        self._now = 0.0
        self._pace = pace
        self._anchor = (time.monotonic(), 0.0)
        self._seq = itertools.count()
        self._participants: set[_Participant] = set()
        self._ready: deque[_Participant] = deque()
        self._running: _Participant | None = None
        self._deadlines: list[tuple[float, int, _Participant]] = []
        self._fd_waiters: list[_Participant] = []
        self._links: list[_PtyLink] = []
        self._awaiting_since: float | None = None
        self._closed = False
        creator = self._register(threading.current_thread().name)
        creator.state, self._running = "running", creator
        self._local.me = creator
        self._scheduler = threading.Thread(target=self._schedule, name="sim-clock", daemon=True)
        self._scheduler.start()

    # ----- time ---------------------------------------------------------------------------------------------

    @property
    def speed(self) -> float:
        """Simulated seconds per real second at most (infinite when unpaced)."""
        return self._pace if self._pace is not None else float("inf")

    def now(self) -> float:
        return self._now

    def sleep(self, seconds: float) -> None:
        """Wait ``seconds`` of simulated time (0: let every participant that is ready run first)."""
        me = self._me()
        if me is None:
            self._poll(lambda: False, self._now + max(seconds, 0.0))
            return
        with self._lock:
            self._wait(me, "sleep", self._now + max(float(seconds), 0.0))
        me.wake.acquire()

    def wait_readable(self, fds: Iterable[int], timeout: float | None = None) -> list[int]:
        """The fds that are readable, waiting up to ``timeout`` simulated seconds (None: for ever) for one to be."""
        fds = tuple(fds)
        me = self._me()
        if me is None:
            deadline = None if timeout is None else self._now + max(timeout, 0.0)
            found: list[int] = []

            def readable() -> bool:
                found[:] = _readable_fds(fds, POLL_S)
                return bool(found)

            self._poll(readable, deadline, wall_wait=False)
            return found
        with self._lock:
            self._wait(me, "read", None if timeout is None else self._now + max(float(timeout), 0.0), fds=fds)
        me.wake.acquire()
        return _readable_fds(fds)

    # ----- participants -------------------------------------------------------------------------------------

    def thread(self, target: Callable[[], object], name: str) -> SimThread:
        """A participant thread running ``target`` (call ``start``)."""
        return SimThread(self, target, name)

    def leave(self) -> None:
        """The calling thread stops taking part (the GUI's thread, before its event loop)."""
        me = self._me()
        if me is None:
            return
        with self._lock:
            self._retire(me)
        self._local.me = None

    def condition(self) -> _Condition:
        return _Condition(self)

    def lock(self) -> SimLock:
        return SimLock(self)

    def event(self) -> SimEvent:
        return SimEvent(self)

    def executor(self, workers: int, name: str) -> SimExecutor:
        return SimExecutor(self, workers, name)

    def close(self) -> None:
        """Stop the scheduler (after the participant threads have ended)."""
        with self._lock:
            self._closed = True
            self._kick.notify_all()

    # ----- bytes through a pseudo-terminal ------------------------------------------------------------------

    def link_pty(self, master: int, slave: int) -> None:
        """Follow the bytes through the pty whose ends this process holds open as ``master`` and ``slave``."""
        link = _PtyLink(master, os.fstat(slave).st_rdev, _Flow(master), _Flow(slave))
        with self._lock:
            self._links.append(link)

    def unlink_pty(self, master: int) -> None:
        with self._lock:
            self._links = [link for link in self._links if link.master != master]

    def sent(self, fd: int, count: int) -> None:
        """``count`` bytes were written to ``fd``."""
        flow = self._flow(fd, writing=True)
        if flow is not None and count > 0:
            with self._lock:
                flow.written += count

    def received(self, fd: int, count: int) -> None:
        """``count`` bytes were read (or discarded) from ``fd``."""
        flow = self._flow(fd, writing=False)
        if flow is not None and count > 0:
            with self._lock:
                flow.taken += count

    def _flow(self, fd: int, writing: bool) -> _Flow | None:
        for link in self._links:
            if fd == link.master:
                return link.to_slave if writing else link.to_master
        if not self._links:
            return None
        try:
            device = os.fstat(fd).st_rdev
        except OSError:
            return None
        for link in self._links:
            if device == link.slave_device:
                return link.to_master if writing else link.to_slave
        return None

    # ----- the scheduler (called with self._lock held unless said otherwise) --------------------------------

    def _me(self) -> _Participant | None:
        return getattr(self._local, "me", None)

    def _register(self, name: str) -> _Participant:
        participant = _Participant(name)
        with self._lock:
            self._participants.add(participant)
        return participant

    def _retire(self, participant: _Participant) -> None:
        """A participant stops taking part (lock held): it leaves the simulation to the next one."""
        self._participants.discard(participant)
        if self._running is participant:
            self._running = None
            self._pass_on()

    def _wait(self, me: _Participant, what: str, deadline: float | None, fds: tuple[int, ...] = (),
              condition: _Condition | None = None) -> None:
        """``me`` begins to wait (lock held); the simulation passes to the next participant."""
        me.state, me.what, me.token = "waiting", what, next(self._seq)
        me.deadline, me.fds, me.condition, me.timed_out = deadline, fds, condition, False
        if deadline is not None:
            heapq.heappush(self._deadlines, (deadline, me.token, me))
        if fds:
            self._fd_waiters.append(me)
        if self._running is me:
            self._running = None
        self._pass_on()

    def _ready_up(self, participant: _Participant, timed_out: bool = False) -> None:
        """A waiting participant's wait is over (lock held); it runs when its turn comes."""
        if participant.state != "waiting":
            return
        if participant.fds:
            self._fd_waiters.remove(participant)
        if participant.condition is not None:
            participant.condition._forget(participant)
        participant.state, participant.timed_out = "ready", timed_out
        participant.deadline, participant.fds, participant.condition = None, (), None
        self._ready.append(participant)

    def _pass_on(self) -> None:
        """Let the next ready participant run once every byte under way has arrived (lock held; it is let go
        while bytes are awaited), or leave the choice of what comes next to the scheduler."""
        while self._running is None:
            if not self._ready:
                self._kick.notify_all()
                return
            if not self._arrived():
                continue
            participant = self._ready.popleft()
            participant.state, self._running = "running", participant
            participant.wake.release()

    def _arrived(self) -> bool:
        """True when every byte written into a linked pty can be read at its other end (lock held); otherwise
        waits a moment with the lock let go and returns False. Bytes that do not arrive within
        ``DELIVERY_WAIT_S`` are given up on."""
        late = [flow for link in self._links for flow in (link.to_master, link.to_slave) if flow.under_way() > 0]
        if not late:
            self._awaiting_since = None
            return True
        now = time.monotonic()
        if self._awaiting_since is None:
            self._awaiting_since = now
        elif now - self._awaiting_since > DELIVERY_WAIT_S:
            for flow in late:
                log.warning("simulated clock: %d bytes written to a pty did not arrive; not waiting for them any more",
                            flow.under_way())
                flow.taken += flow.under_way()
            self._awaiting_since = None
            return True
        self._kick.wait(ARRIVAL_POLL_S)
        return False

    def _schedule(self) -> None:
        """The scheduler thread: whenever no participant runs nor is ready, wake the readers whose data has come,
        else move time to the next deadline (keeping ``pace``) and wake whoever waits for it."""
        stalled_since = None
        with self._lock:
            while not self._closed:
                if self._running is not None or self._ready or not self._participants:
                    self._kick.wait()
                    continue
                if not self._arrived():
                    continue
                readers = [p for p in self._fd_waiters if _readable_fds(p.fds)]
                if readers:
                    for participant in readers:
                        self._ready_up(participant)
                    self._pass_on()
                    continue
                deadline = self._next_deadline()
                if deadline is None:
                    stalled_since = stalled_since or time.monotonic()
                    if time.monotonic() - stalled_since > STALL_REPORT_S:
                        log.error("simulated clock stalled: every simulated thread waits for something that cannot "
                                  "come: %s", self._describe())
                        stalled_since = time.monotonic()
                    self._kick.wait(POLL_S)
                    continue
                stalled_since = None
                behind = self._wall_until(deadline)
                if behind > 0:
                    self._kick.wait(min(behind, POLL_S))
                    continue
                self._now = max(self._now, deadline)
                while self._deadlines and self._deadlines[0][0] <= self._now:
                    _, token, participant = heapq.heappop(self._deadlines)
                    if participant.token == token:
                        self._ready_up(participant, timed_out=True)
                self._pass_on()

    def _next_deadline(self) -> float | None:
        while self._deadlines:
            deadline, token, participant = self._deadlines[0]
            if participant.token == token and participant.state == "waiting":
                return deadline
            heapq.heappop(self._deadlines)
        return None

    def _wall_until(self, deadline: float) -> float:
        """Real seconds to wait before simulated time may reach ``deadline`` at the clock's pace (0: go on)."""
        if self._pace is None:
            return 0.0
        wall, simulated = self._anchor
        behind = wall + (deadline - simulated) / self._pace - time.monotonic()
        if behind < -0.1:
            self._anchor = (time.monotonic(), self._now)
            return 0.0
        return max(behind, 0.0)

    def _describe(self) -> str:
        return "; ".join(f"{p.name} ({p.state} {p.what})" for p in sorted(self._participants, key=lambda p: p.name))

    def _poll(self, done: Callable[[], bool], deadline: float | None, wall_wait: bool = True) -> None:
        """How a thread that is not a participant waits: checking ``done`` until it holds or simulated time
        passes ``deadline``."""
        while not done() and (deadline is None or self._now < deadline):
            if wall_wait:
                time.sleep(POLL_S)


def _readable_fds(fds: tuple[int, ...], timeout: float = 0.0) -> list[int]:
    """Those of ``fds`` that can be read (waiting up to ``timeout`` real seconds), or all of them when one is no
    longer open (its reader then learns so itself)."""
    try:
        return select.select(fds, [], [], timeout)[0]
    except (OSError, ValueError):
        return list(fds)


class _Condition:
    """A condition variable whose waits are in simulated time (``wait(timeout)`` returns False on timeout)."""

    def __init__(self, clock: SimClock):
        self._clock = clock
        self._mutex = threading.Lock()
        self._waiters: deque[_Participant | threading.Event] = deque()

    def __enter__(self):
        self._mutex.acquire()
        return self

    def __exit__(self, *exc) -> None:
        self._mutex.release()

    def wait(self, timeout: float | None = None) -> bool:
        """Release the mutex, wait for a notify or ``timeout`` simulated seconds, take the mutex again."""
        clock = self._clock
        me = clock._me()
        deadline = None if timeout is None else clock._now + max(float(timeout), 0.0)
        if me is None:
            signal = threading.Event()
            with clock._lock:
                self._waiters.append(signal)
            self._mutex.release()
            try:
                clock._poll(lambda: signal.wait(POLL_S), deadline, wall_wait=False)
            finally:
                self._mutex.acquire()
                with clock._lock:
                    if signal in self._waiters:
                        self._waiters.remove(signal)
            return signal.is_set()
        with clock._lock:
            self._waiters.append(me)
            clock._wait(me, "condition", deadline, condition=self)
        self._mutex.release()
        me.wake.acquire()
        self._mutex.acquire()
        return not me.timed_out

    def wait_for(self, predicate: Callable[[], bool], timeout: float | None = None) -> bool:
        deadline = None if timeout is None else self._clock.now() + timeout
        while not predicate():
            remaining = None if deadline is None else deadline - self._clock.now()
            if remaining is not None and remaining <= 0:
                return predicate()
            self.wait(remaining)
        return True

    def notify(self, n: int = 1) -> None:
        """Wake up to ``n`` waiters, first come first."""
        clock = self._clock
        with clock._lock:
            for _ in range(min(n, len(self._waiters))):
                waiter = self._waiters.popleft()
                if isinstance(waiter, threading.Event):
                    waiter.set()
                else:
                    waiter.condition = None
                    clock._ready_up(waiter)
            clock._pass_on()

    def notify_all(self) -> None:
        self.notify(len(self._waiters))

    def _forget(self, participant: _Participant) -> None:
        """A waiter timed out (clock lock held)."""
        if participant in self._waiters:
            self._waiters.remove(participant)


class SimLock:
    """A mutual-exclusion lock whose waits are in simulated time (not re-entrant)."""

    def __init__(self, clock: SimClock):
        self._condition = _Condition(clock)
        self._held = False

    def acquire(self, blocking: bool = True, timeout: float = -1) -> bool:
        with self._condition:
            if not blocking and self._held:
                return False
            if not self._condition.wait_for(lambda: not self._held, None if timeout < 0 else timeout):
                return False
            self._held = True
            return True

    def release(self) -> None:
        with self._condition:
            if not self._held:
                raise RuntimeError("release of an unlocked SimLock")
            self._held = False
            self._condition.notify()

    def locked(self) -> bool:
        return self._held

    def __enter__(self):
        self.acquire()
        return self

    def __exit__(self, *exc) -> None:
        self.release()


class SimEvent:
    """A flag threads can wait for in simulated time, like ``threading.Event``."""

    def __init__(self, clock: SimClock):
        self._condition = _Condition(clock)
        self._flag = False

    def is_set(self) -> bool:
        return self._flag

    def set(self) -> None:
        with self._condition:
            self._flag = True
            self._condition.notify_all()

    def clear(self) -> None:
        with self._condition:
            self._flag = False

    def wait(self, timeout: float | None = None) -> bool:
        with self._condition:
            return self._condition.wait_for(lambda: self._flag, timeout)


class SimThread:
    """A participant thread: it waits for its turn, runs ``target``, and on its end leaves the simulation."""

    def __init__(self, clock: SimClock, target: Callable[[], object], name: str):
        self._clock, self._target, self.name = clock, target, name
        self._finished = SimEvent(clock)
        self._thread: threading.Thread | None = None

    def start(self) -> SimThread:
        clock = self._clock
        participant = clock._register(self.name)
        with clock._lock:
            participant.token = next(clock._seq)
            clock._ready.append(participant)
            clock._pass_on()
        self._thread = threading.Thread(target=self._main, args=(participant,), name=self.name, daemon=True)
        self._thread.start()
        return self

    def _main(self, participant: _Participant) -> None:
        clock = self._clock
        clock._local.me = participant
        participant.wake.acquire()
        try:
            self._target()
        except Exception:
            log.exception("simulated thread %s failed", self.name)
        finally:
            self._finished.set()
            with clock._lock:
                clock._retire(participant)

    def join(self, timeout: float | None = None) -> bool:
        """Wait (simulated s) for the thread's end; True when it has ended."""
        return self._finished.wait(timeout)

    def is_alive(self) -> bool:
        return self._thread is not None and not self._finished.is_set()


class SimExecutor:
    """``workers`` participant threads running submitted calls in order (a ThreadPoolExecutor in simulated time);
    ``submit`` returns a ``concurrent.futures.Future``."""

    def __init__(self, clock: SimClock, workers: int, name: str):
        self._condition = _Condition(clock)
        self._jobs: deque[tuple[Future, Callable, tuple]] = deque()
        self._closed = False
        self._threads = [SimThread(clock, self._work, f"{name}-{i}").start() for i in range(workers)]

    def submit(self, function: Callable, *args) -> Future:
        future: Future = Future()
        with self._condition:
            if self._closed:
                raise RuntimeError("cannot submit after shutdown")
            self._jobs.append((future, function, args))
            self._condition.notify()
        return future

    def shutdown(self, wait: bool = True, cancel_futures: bool = False) -> None:
        with self._condition:
            self._closed = True
            if cancel_futures:
                while self._jobs:
                    self._jobs.popleft()[0].cancel()
            self._condition.notify_all()
        if wait:
            for thread in self._threads:
                thread.join()

    def _work(self) -> None:
        while True:
            with self._condition:
                self._condition.wait_for(lambda: self._jobs or self._closed)
                if not self._jobs:
                    return
                future, function, args = self._jobs.popleft()
            if future.set_running_or_notify_cancel():
                try:
                    future.set_result(function(*args))
                except BaseException as error:
                    future.set_exception(error)
