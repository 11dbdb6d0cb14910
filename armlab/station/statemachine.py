"""The station's one state machine: which behaviour runs, its status message, and the e-stop.

A behaviour is a step routine (``armlab.station.routines``). ``tick()`` — called ~100 times a second by the GUI's timer,
or in a loop by the headless runner — polls the current routine's wait and resumes it when the wait is over;
nothing in a tick blocks on hardware. ``estop()`` acts at once: it e-stops the arm (the torque-off broadcast
goes out at once, the servos' confirmations follow on the arm's own thread), abandons the routine and stays in
``estop`` until the arm is initialised again. Each tick also shows what the arm's thread reports by itself: the
e-stop's confirmations, a lost serial port being reconnected, and its return. How the last routine ended — its
status and the exception that ended it, if any — is kept in ``outcome``.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum

from armlab.errors import ArmLabError
from armlab.station.routines import Routine, Say, Wait

log = logging.getLogger(__name__)


class State(StrEnum):
    """The station's fixed states; each event runs in a state named after it (e.g. "pick_n_sort")."""

    IDLE = "idle"
    INITIALIZE = "initialize"
    MANUAL = "manual"
    ESTOP = "estop"
    CALIBRATE = "calibrate"
    DETECT = "detect"
    TEACH = "teach"
    REPEAT = "repeat"
    CLICK_GRAB = "click_grab"
    CLICK_PLACE = "click_place"
    SLEEP = "sleep"


Listener = Callable[[str, str], None]
"""Called with (state, status message) whenever either changes."""


def display_name(state: str) -> str:
    """A state's name for people when it is given none: "click_grab" → "Click grab"."""
    return str(state).replace("_", " ").capitalize()


@dataclass(frozen=True)
class Outcome:
    """How a routine ended: the ``state`` it ran in, the ``status`` it left, the exception that ended it
    (``error``: an ArmLabError it raised, or any other exception of a crash; None otherwise), and whether it was
    ``stopped`` before its end (Stop, an e-stop, another routine started, ``run``'s timeout, or refused to start
    during an e-stop)."""

    state: str
    status: str
    error: Exception | None = None
    stopped: bool = False

    @property
    def ok(self) -> bool:
        """The routine ran to its end and returned."""
        return self.error is None and not self.stopped


class StateMachine:
    """Runs one routine at a time for the station; thread-compatible only from its owner's thread, except
    ``estop`` which may be called from any thread."""

    def __init__(self, control, clock):
        self.control = control
        self.clock = clock
        self.state: str = str(State.IDLE)
        self.status: str = "Idle — waiting for input"
        self._routine: Routine | None = None
        self._wait: Wait | None = None
        self.title = display_name(self.state)
        """The state's name for people (an event's title, with its apostrophe), as ``start`` was given it."""
        self._listeners: list[Listener] = []
        self._estop_reason = ""
        self._arm_news = ("", "")
        """The arm's (e-stop status, link status) as last shown."""
        self.outcome: Outcome | None = None
        """How the last routine ended; None while one runs or before the first."""

    # --- observers ------------------------------------------------------------------------------------------

    def subscribe(self, listener: Listener) -> None:
        self._listeners.append(listener)

    def _set(self, state: str | None = None, status: str | None = None, title: str = "") -> None:
        changed = False
        if state is not None and (state, title or display_name(state)) != (self.state, self.title):
            self.state, self.title, changed = state, title or display_name(state), True
        if status is not None and status != self.status:
            self.status, changed = status, True
        if changed:
            for listener in self._listeners:
                listener(self.state, self.status)

    def say(self, status: str) -> None:
        """Show a status message without changing state (a routine yields ``Say`` instead)."""
        self._set(status=status)

    # --- running behaviours ---------------------------------------------------------------------------------

    @property
    def busy(self) -> bool:
        return self._routine is not None

    def start(self, state: str, routine: Routine | None, status: str, title: str = "") -> bool:
        """Switch to ``state`` running ``routine`` (None: just the state, e.g. manual), shown to people as
        ``title`` (default ``display_name(state)``). Refused (False) during an e-stop unless the state is
        ``initialize`` (``outcome`` then records the routine as stopped); a running routine is abandoned first,
        and the log says so."""
        state = str(state)
        title = title or display_name(state)
        if self.state == State.ESTOP and state != State.INITIALIZE:
            refused = "E-stop is on: initialise the arm first"
            if routine is not None:
                self.outcome = Outcome(state, refused, stopped=True)
            self._set(status=refused)
            return False
        if self._routine is not None:
            log.info("%s abandoned: %s started", self.title, title)
        self._abandon(status)
        self._routine, self._wait = routine, None
        if routine is not None:
            self.outcome = None
        self._set(state, status, title)
        return True

    def stop(self, status: str = "Stopped — idle") -> None:
        """Abandon the current routine (not an e-stop: the arm keeps its torque and holds where it is)."""
        if self.state == State.ESTOP:
            return
        self._abandon(status)
        self.control.cancel_pending("stopped")
        self._set(str(State.IDLE), status)

    def estop(self, reason: str = "", *, wait: bool = True) -> None:
        """Torque off on every servo now, drop the routine and all queued commands, stay in ``estop``; returns at
        once and never raises. The torque-off broadcast goes out from this thread, or with ``wait=False`` (the
        GUI's thread, which must never wait for the bus) from the arm's e-stop thread; the status then follows the
        servos' confirmations (``tick``)."""
        self.control.estop(wait=wait)
        self._estop_reason = reason
        message = self._estop_message()
        self._abandon(message)
        self._set(str(State.ESTOP), message)

    def _estop_message(self) -> str:
        arm = self.control.arm
        reason = f" ({self._estop_reason})" if self._estop_reason else ""
        progress = "; ".join(part for part in (arm.estop_status, arm.link_status) if part) or "torque off"
        return f"EMERGENCY STOP{reason} — {progress}; support the arm, then Initialize to continue"

    def _follow_arm(self) -> None:
        """Show news from the arm's own thread: e-stop confirmations, a lost port, reconnecting, reconnected."""
        arm = self.control.arm
        news = (arm.estop_status, arm.link_status)
        if news == self._arm_news:
            return
        was_lost = bool(self._arm_news[1])
        self._arm_news = news
        if self.state == State.ESTOP:
            self._set(status=self._estop_message())
        elif news[1]:
            self._set(status=f"Arm: {news[1]}")
        elif was_lost:
            self._set(status="Arm reconnected" + ("" if arm.torque_enabled else "; torque is off: press Initialize"))

    def tick(self) -> None:
        """Show the arm's news, then advance the current routine by at most one step."""
        self._follow_arm()
        routine = self._routine
        if routine is None:
            return
        try:
            if self._wait is not None and not self._wait.over(self.clock.now()):
                return
            wait = routine.send(None)
            while isinstance(wait, Say):
                self._set(status=wait.text)
                wait = routine.send(None)
            self._wait = wait
        except StopIteration as end:
            self._end(None if self.state == State.MANUAL else str(State.IDLE), end.value or "Done — idle")
        except ArmLabError as error:
            log.info("routine in state %s stopped: %s", self.state, error)
            self._end(str(State.IDLE), f"{self.title} failed: {error}", error)
        except Exception as error:  # never let a routine bug take the station down
            log.exception("routine in state %s crashed", self.state)
            self._end(str(State.IDLE), f"Internal error in {self.state}: {error} (details in the log)", error)

    def _end(self, state: str | None, status: str, error: Exception | None = None) -> None:
        """The routine has ended (returned, or raised ``error``): record its outcome, go to ``state`` with
        ``status``."""
        self._routine, self._wait = None, None
        self.outcome = Outcome(self.state, status, error)
        self._set(state, status)

    def run(self, state: str, routine: Routine, status: str = "", timeout: float = 600.0,
            tick_period: float = 0.005, title: str = "") -> str:
        """Run ``routine`` in ``state`` (shown as ``title``, as for ``start``) to its end on this thread
        (headless use), ticking every ``tick_period`` s of clock time; returns the final status (how it ended is in
        ``outcome``). After ``timeout`` s of clock time it is abandoned."""
        title = title or display_name(state)
        if not self.start(state, routine, status or title, title):
            return self.status
        deadline = self.clock.now() + timeout
        while self.busy:
            if self.clock.now() > deadline:
                self.stop(f"{state} abandoned after {timeout:.0f} s")
                break
            self.tick()
            self.clock.sleep(tick_period)
        return self.status

    def _abandon(self, status: str) -> None:
        """Close the running routine, if any, recording it as stopped with ``status``."""
        if self._routine is not None:
            self._routine.close()
            self.outcome = Outcome(self.state, status, stopped=True)
        self._routine, self._wait = None, None
