"""The event panel: the event in hand, its level and rules in one line; while it runs, the clock against its
time limit (station clock s: simulated seconds in simulation) and the live score with what each placement
earned; at its end the result (points of the maximum, time, what went wrong) and the result document.

Scores come from ``tasks.event_record.board_score`` (the world's truth in simulation, under 0.5 ms; the camera's
detections on hardware, tens of ms), measured off the GUI thread through the station's jobs about once a second.
"""

from __future__ import annotations

import html
import logging
from concurrent.futures import Future
from dataclasses import dataclass, field

from PyQt6.QtCore import QTimer, pyqtSignal
from PyQt6.QtWidgets import QGroupBox, QHBoxLayout, QLabel, QPushButton, QVBoxLayout

from armlab.station.statemachine import Outcome
from armlab.tasks.event_record import FINISHED, BoardScore, board_score, ending, result_document
from armlab.tasks.events import EVENTS
from armlab.tasks.scoring import Score

log = logging.getLogger("armlab.station")

REFRESH_MS = 1000
"""How often (ms of real time) the clock and the live score of a running event are refreshed."""
RESULT_POLL_MS = 50
"""How often (ms) an ended run's final score is looked for."""
PLACEMENTS_SHOWN = 4
"""How many of the latest placements the panel lists."""


@dataclass
class _Run:
    """One event run the panel follows: its board score, start and end (station clock s), how it ended
    (status, failure, the routine's last message), the score being measured (its Future and the run's time it
    is for, s), the last score shown and the placements seen."""

    name: str
    level: int
    board: BoardScore
    started: float
    ended: float | None = None
    ending: tuple[str, str, str] = ("", "", "")
    job: tuple[Future, float] | None = None
    shown: Score | None = None
    placements: list[str] = field(default_factory=list)


class EventPanel(QGroupBox):
    """The event of ``station`` prepared, running or just ended; its layout on a ``seed`` (None: unknown).

    ``start_clicked(name)``: its Start button; ``finished(document, summary)``: an ended run's result document
    (as ``armlab event`` prints it) and its one-line summary, once its final score is in."""

    start_clicked = pyqtSignal(str)
    finished = pyqtSignal(dict, str)

    def __init__(self, station, seed: int | None = None, parent=None):
        super().__init__("Event", parent)
        self.station = station
        self.seed = seed
        self.name = ""
        """The event shown ("" before one is prepared or started)."""
        self.document: dict | None = None
        """The result document of the last run shown; None until its final score is in."""
        self._run: _Run | None = None
        self._finishing: list[_Run] = []
        self.heading = QLabel()
        self.heading.setWordWrap(True)
        self.clock_label = QLabel()
        self.score_label = QLabel()
        self.start_button = QPushButton("Start")
        self.start_button.clicked.connect(lambda: self.start_clicked.emit(self.name))
        self.placements_label = QLabel()
        self.placements_label.setWordWrap(True)
        self.result_label = QLabel()
        self.result_label.setWordWrap(True)
        line = QHBoxLayout()
        line.setSpacing(24)
        line.addWidget(self.clock_label)
        line.addWidget(self.score_label, 1)
        line.addWidget(self.start_button)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(6, 2, 6, 4)
        layout.setSpacing(2)
        layout.addWidget(self.heading)
        layout.addLayout(line)
        layout.addWidget(self.placements_label)
        layout.addWidget(self.result_label)
        self._refresh_timer = QTimer(self)
        self._refresh_timer.timeout.connect(self.refresh)
        self._result_timer = QTimer(self)
        self._result_timer.timeout.connect(self._collect_results)
        self.hide()

    @property
    def running(self) -> bool:
        """An event run is being followed and has not ended."""
        return self._run is not None and self._run.ended is None

    # --- what the window tells it ----------------------------------------------------------------------------

    def prepare(self, name: str, level: int) -> None:
        """Show event ``name`` at ``level`` ready to start (Start here or the event's button)."""
        self._show_event(name, level)
        self.clock_label.setText(self._clock_text(0.0))
        self.score_label.setText("Ready: press Start or the event's button")
        self.start_button.show()

    def begin(self, name: str, level: int) -> None:
        """The event's routine has just started: follow it from the station clock's present time."""
        self._show_event(name, level)
        self.start_button.hide()
        self._run = _Run(name, level, board_score(self.station, name, level), self.station.clock.now())
        self.score_label.setText(f"{self._run.board.label}: …")
        self.refresh()
        self._refresh_timer.start(REFRESH_MS)

    def end(self, outcome: Outcome) -> None:
        """The running event's routine has ended as ``outcome`` says: score the board once more for its result
        (``finished`` follows)."""
        run = self._run
        if not self.running:
            return
        self._refresh_timer.stop()
        run.ended = self.station.clock.now()
        elapsed = run.ended - run.started
        failure = outcome.status if outcome.error is not None else ""
        run.ending = (ending(outcome, elapsed, EVENTS[run.name].time_limit_s), failure, outcome.status)
        self.clock_label.setText(self._clock_text(elapsed))
        self._measure(run, elapsed)
        self._finishing.append(run)
        self._result_timer.start(RESULT_POLL_MS)

    def stop(self) -> None:
        """Stop following every run (the window is closing)."""
        self._refresh_timer.stop()
        self._result_timer.stop()
        self._run = None
        self._finishing.clear()

    # --- measuring -------------------------------------------------------------------------------------------

    def refresh(self) -> None:
        """The running event's clock and newest score; then the next score is asked for."""
        run = self._run
        if not self.running:
            return
        elapsed = self.station.clock.now() - run.started
        self.clock_label.setText(self._clock_text(elapsed))
        if run.job is not None and run.job[0].done():
            self._show_score(run, *self._take_score(run))
        if run.job is None:
            self._measure(run, elapsed)

    def _collect_results(self) -> None:
        """Finish each ended run whose final score is in."""
        for run in [r for r in self._finishing if r.job[0].done()]:
            self._finishing.remove(run)
            self._finish(run, self._take_score(run)[0])
        if not self._finishing:
            self._result_timer.stop()

    def _measure(self, run: _Run, elapsed: float) -> None:
        """Ask the station's jobs for ``run``'s score after ``elapsed`` s."""
        run.job = (self.station.run_job(run.board.measure, elapsed), elapsed)

    def _take_score(self, run: _Run) -> tuple[Score, float]:
        """The score ``run``'s finished job measured (or 0 of 0 saying why it could not be measured) and the
        run's time it is for (s); the job is then done with."""
        (job, elapsed), run.job = run.job, None
        error = job.exception()
        if error is None:
            return job.result(), elapsed
        log.error("scoring the event failed", exc_info=error)
        return Score(0, 0, (f"not scored: {error}",)), elapsed

    # --- texts -----------------------------------------------------------------------------------------------

    def _show_event(self, name: str, level: int) -> None:
        event = EVENTS[name]
        self.name, self.document = name, None
        title, rules = html.escape(event.title, quote=False), html.escape(event.rules, quote=False)
        self.heading.setText(f"<b>{title}</b> level {level} — {rules}")
        self.placements_label.clear()
        self.result_label.clear()
        self.show()

    def _clock_text(self, elapsed: float) -> str:
        simulated = " (simulated)" if self.station.simulated else ""
        return f"Time {elapsed:.0f} of {EVENTS[self.name].time_limit_s:.0f} s{simulated}"

    def _show_score(self, run: _Run, result: Score, elapsed: float) -> None:
        """Show ``run``'s score after ``elapsed`` s if it is the run shown; a change of points since its last
        score is a placement, listed with what it changed."""
        shown, run.shown = run.shown, result
        if shown is not None and result.points != shown.points:
            changed = [d for d in result.details if d not in shown.details] or list(result.details)
            text = f"{result.points - shown.points:+d} at {elapsed:.0f} s ({'; '.join(changed)})"
            log.info("%s: %s", EVENTS[run.name].title, text)
            run.placements.append(text)
        if run is self._run:
            self.score_label.setText(f"{run.board.label}: {result.points} of {result.max_points} points")
            if run.placements:
                self.placements_label.setText("Placements: " + " · ".join(run.placements[-PLACEMENTS_SHOWN:]))

    def _finish(self, run: _Run, result: Score) -> None:
        status, failure, message = run.ending
        elapsed = run.ended - run.started
        self._show_score(run, result, elapsed)
        document = result_document(run.name, run.level, self.seed, result, elapsed, status, failure, message)
        went = "; ".join([status, *([] if result.full else result.details)])
        points = f"{result.points} of {result.max_points} points in {elapsed:.1f} s"
        if run is self._run:
            self.document = document
            colour = "#2e7d32" if status == FINISHED else "#c62828"
            self.result_label.setStyleSheet(f"font-weight: bold; color: {colour}")
            self.result_label.setText(f"Result: {points} — {went}")
        self.finished.emit(document, f"{EVENTS[run.name].title} level {run.level}, {run.board.label.lower()}: "
                                     f"{points}; {went}")
