"""Stack 'em high level 3's arches and semicircles: semicircle, arch, semicircle, … each arch over the semicircle
under it, so that the six stand as one rectangle, in rainbow order from the bottom (world frame, mm, rad; s).

Every piece is held by its two ends, the fingers along one axis for all six (a semicircle's ridge, across an
arch's span), and every piece is sent to the same spot: the fingers centre each piece between them, and the
arm's error is the same for the same spot, so the ends of each piece come down flush with those of the piece
under it (a finger would otherwise land on them) and each arch over its semicircle. The camera confirms each
piece and gives the height the next one goes on.
"""

from __future__ import annotations

import math

from armlab.errors import ArmLabError
from armlab.planning.planner import Planner
from armlab.station.routines import Routine, Say
from armlab.tasks.layouts import RAINBOW


def order(planner: Planner) -> list[tuple[str, str]]:
    """(kind, colour) of the pieces seen, bottom up: semicircles and arches alternately, each in rainbow order."""
    by_kind = {kind: sorted((p.color for p in planner.scene.pieces(kind)), key=RAINBOW.index)
               for kind in ("semicircle", "arch")}
    sequence = []
    for semicircle, arch in zip(by_kind["semicircle"], by_kind["arch"], strict=False):
        sequence += [("semicircle", semicircle), ("arch", arch)]
    return sequence


def build_rectangle(planner: Planner, x: float, y: float, spare, deadline: float) -> Routine:
    """Stack the arches and semicircles seen at (x, y) mm; returns a status line. Stops (saying why) when a
    piece is not found, cannot be placed, or the clock passes ``deadline`` (s)."""
    clock = planner.parts.clock
    yield from planner.look()
    sequence = order(planner)
    fingers, support, done = math.atan2(y, x) + math.pi / 2.0, 0.0, 0
    for kind, color in sequence:
        if clock.now() > deadline:
            return f"time is up with {done} arches and semicircles stacked"
        found = planner.scene.find(color, "large", near=(x, y), kind=kind)
        if found is None:
            return f"the {color} {kind} is no longer seen; {done} arches and semicircles stacked"
        yield Say(f"rectangle: the {color} {kind}, piece {done + 1} of {len(sequence)}")
        try:
            placed = yield from planner.transfer(found, x, y, support, fingers, spare_spots=spare)
        except ArmLabError as error:
            return f"{error}; {done} arches and semicircles stacked"
        support = placed.z if kind == "arch" else support
        done += 1
    return f"{done} arches and semicircles stacked"
