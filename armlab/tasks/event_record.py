"""One event run's record: its score from what stands on the board now, how it ended, and the result document
``armlab event`` prints and the station window saves (world mm, clock s).

In simulation the score is the official one of the workcell's objects (ground truth); on hardware the truth is
not known, so it is the score of the blocks the camera sees (``seen_pieces``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from armlab.block_sizes import CUBE_EDGE_MM
from armlab.errors import ArmLabError
from armlab.station.statemachine import Outcome
from armlab.tasks.events import EVENTS, score
from armlab.tasks.scoring import Score
from armlab.vision.colors import UNKNOWN

FINISHED = "finished"
"""The status of a run whose routine returned within the time limit."""


@dataclass(frozen=True)
class SeenPiece:
    """A block the camera sees, as scoring reads a piece (``scoring.Piece``): an upright cube whose bottom face
    is centred at (x, y, z) world mm."""

    id: int
    color: str
    size: str
    x: float
    y: float
    z: float
    kind: str = "cube"
    upright: bool = True

    @property
    def dims(self) -> tuple[float, float, float]:
        edge = CUBE_EDGE_MM[self.size]
        return edge, edge, edge

    @property
    def bottom(self) -> float:
        return self.z

    @property
    def top(self) -> float:
        return self.z + CUBE_EDGE_MM[self.size]


def seen_pieces(detections) -> list[SeenPiece]:
    """Every block in ``detections`` (a ``vision.blocks.Detections``), the blocks under each stack's top
    included, stacked from the board up at their sizes' edges (the measured heights of a stack's faces lie a
    few mm off, more than scoring allows between a block and the one it stands on). A block whose colour the
    camera cannot see is left out, and with it the blocks on it."""
    pieces = []
    for top in detections.blocks:
        bottom = 0.0
        for block in (*top.below, top):
            if block.color == UNKNOWN:
                break
            pieces.append(SeenPiece(len(pieces), block.color, block.size, block.x, block.y, bottom))
            bottom += CUBE_EDGE_MM[block.size]
    return pieces


@dataclass(frozen=True)
class BoardScore:
    """How to score event ``name`` at ``level`` from the board now: ``measure(elapsed_s)`` gives the Score
    (slow on hardware: a detection); ``label`` says what it is scored from."""

    name: str
    level: int
    measure: Callable[[float], Score]
    label: str


def truth_score(world, name: str, level: int) -> BoardScore:
    """The official score from the simulated ``world``'s objects and events (ground truth), as the command
    line scores a run; under 0.5 ms."""
    return BoardScore(name, level, lambda elapsed: score(name, level, world.objects, elapsed, world.events), "Score")


def camera_score(camera, perception, name: str, level: int) -> BoardScore:
    """The score of the blocks the camera's latest frame shows (``perception.detect``: tens of ms); distractors
    count as untouched, arches and semicircles are not seen. A frame that cannot be scored gives 0 of 0 and
    says why."""
    def measure(elapsed: float) -> Score:
        frame = camera.latest()
        try:
            if frame is None:
                raise ArmLabError("no camera frame yet")
            return score(name, level, seen_pieces(perception.detect(frame)), elapsed)
        except ArmLabError as error:
            return Score(0, 0, (f"not scored: {error}",))

    return BoardScore(name, level, measure, "Score as the camera sees it")


def board_score(station, name: str, level: int) -> BoardScore:
    """The station's way to score: the truth in simulation, the camera's view on hardware."""
    if station.workcell is not None:
        return truth_score(station.workcell.world, name, level)
    return camera_score(station.camera, station.perception, name, level)


def ending(outcome: Outcome, elapsed_s: float, limit_s: float) -> str:
    """How an event run ended, for people: ``FINISHED``, its routine's failure, "timed out after N s" (its
    time limit) or what stopped it."""
    if outcome.error is not None:
        return outcome.status
    if elapsed_s > limit_s:
        return f"timed out after {limit_s:.0f} s"
    if outcome.stopped:
        return f"stopped: {outcome.status}"
    return FINISHED


def result_document(name: str, level: int, seed: int | None, result: Score, elapsed_s: float, status: str,
                    failure: str, last_message: str) -> dict:
    """The result of one run of event ``name`` (what ``armlab event --headless`` prints): score and maximum,
    time and time limit (s), the score's items, the ``failure`` that ended it ("" when none), its ``status``
    (``ending``) and the routine's ``last_message``; ``seed`` None when the layout came from no seed."""
    return {"event": name, "level": level, "seed": seed, "score": result.points, "max_score": result.max_points,
            "time_s": round(elapsed_s, 1), "time_limit_s": EVENTS[name].time_limit_s, "details": list(result.details),
            "failure": failure, "status": status, "last_message": last_message}
