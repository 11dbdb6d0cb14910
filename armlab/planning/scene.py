"""What the planner knows of the board (world frame, mm, rad): the blocks and objects the camera saw last, the
blocks seen once and hidden since, and the spots no block is set on or taken from; with the questions a pick
and place asks of them: what stands where and how high, which spot is free, what is in a target's way.

A block seen once and hidden later (a tall stack in front of it) stays in the scene where it was seen until it
is picked. Besides cubes the scene offers arches and semicircles as pieces to move (``piece``).
"""

from __future__ import annotations

import math

import numpy as np

from armlab.block_sizes import CUBE_EDGE_MM
from armlab.planning.approach import PIECES, grip
from armlab.station.routines import RoutineError
from armlab.vision.blocks import Block, Detections, Distractor

TRAVEL_MARGIN_MM = 35.0
"""Height above everything seen (and the held block) at which the arm travels (mm)."""
MIN_TRAVEL_Z = 90.0
"""Lowest travel height of the tip (mm), over a bare board."""
NEAR_MM = 30.0
"""Radius (mm) round a point within which a block stands on it or its top makes the surface there."""
OBJECT_REACH_MM = 10.0
"""How much further (mm) than a block an object's centre may be and still make the surface at a point: objects
are longer than blocks."""
OBJECT_FOOTPRINT_MM = 35.0
"""Radius (mm) of a circle around an object that keeps blocks off it."""
SPOT_GAP_MM = 12.0
"""Gap (mm) kept between a free spot's footprint and every other footprint."""
LEVEL_TOLERANCE_MM = 12.0
"""A block's top this close (mm) to the height expected of it stands at that level."""
PLACE_TOLERANCE_MM = 30.0
"""How far from its target a placed block may be found and still count as placed (mm)."""
STAGING_MM = 8.0
"""How far from its target, away from the nearest neighbour, a precise placement first sets its block (mm)."""
SAME_SPOT_MM = 1.0
"""A block this close (mm) to a target, or to the block being staged, is on that spot or is that block."""
SAME_BLOCK_MM = 2.0
"""A seen block this close (mm) to the block being moved is that block."""
STANDS_ABOVE_MM = 10.0
"""Something whose top is this much (mm) above a target's surface stands on the target."""
OBSTACLE_MARGIN_MM = 5.0
"""A block closer to a target than the two half edges plus this (mm) is in the way; so is one whose face comes
within the placed block's half diagonal of the target (a turned block's corner)."""
HIDDEN_PART_MM = 6.0
"""A distractor of a hidden block's colour seen on its spot this close to its top's height (mm) is the part of
it left in view."""
FOOTPRINT_MM = {"large": 28.0, "small": 20.0}
"""Radius (mm) of a circle around a block that keeps other blocks and fingers off it."""


def piece(distractor: Distractor) -> Block:
    """The arch or semicircle ``distractor`` as a piece to move, its yaw the finger axis holding it by its ends
    (along a semicircle's ridge, across an arch's span)."""
    yaw = distractor.yaw + (math.pi / 2 if distractor.kind == "arch" else 0.0)
    return Block(distractor.color, "large", distractor.x, distractor.y, distractor.z, yaw, 0, distractor.confidence,
                 PIECES[distractor.kind].width, distractor.kind)


def _face_gap(block: Block, x: float, y: float, half: float, yaw: float | None) -> float:
    """Horizontal gap (mm, negative: overlap) between ``block``'s top face and a square of half edge ``half``
    centred on (x, y) with its sides along ``yaw`` (rad); when ``yaw`` is None, the circle the square sweeps
    turned any way. Squares: the widest separation along the four side directions."""
    d = np.array([x - block.x, y - block.y])
    b_half = block.edge_mm / 2.0
    a = block.yaw
    if yaw is None:
        local = np.array([[math.cos(a), math.sin(a)], [-math.sin(a), math.cos(a)]]) @ d
        outside = np.maximum(np.abs(local) - b_half, 0.0)
        return float(np.hypot(*outside)) - half * math.sqrt(2.0)
    gaps = []
    for axis, other in ((a, yaw), (yaw, a)):
        turn = abs(math.cos(other - axis)) + abs(math.sin(other - axis))
        for u in (np.array([math.cos(axis), math.sin(axis)]), np.array([-math.sin(axis), math.cos(axis)])):
            own, theirs = (b_half, half) if axis == a else (half, b_half)
            gaps.append(abs(float(d @ u)) - own - theirs * turn)
    return max(gaps)


class Scene:
    """The blocks and objects seen (``detections``: the last look's, and the blocks hidden since an earlier
    one), and the ``reserved`` circles (x, y, radius mm) that ``free_spot`` never offers and a failed move never
    takes its block back from."""

    def __init__(self):
        self.detections = Detections()
        self.reserved: list[tuple[float, float, float]] = []

    @property
    def blocks(self) -> tuple[Block, ...]:
        """The top blocks seen, and those hidden since they were seen."""
        return self.detections.blocks

    @property
    def distractors(self) -> tuple[Distractor, ...]:
        """The objects seen that are not blocks."""
        return self.detections.distractors

    def update(self, seen: Detections) -> Detections:
        """Take in a new look's ``seen``, keeping the blocks it cannot show; returns the scene's detections."""
        self.detections = Detections(seen.blocks + tuple(self._still_hidden(seen)), seen.distractors)
        return self.detections

    def _still_hidden(self, seen: Detections) -> list[Block]:
        """Blocks known from earlier looks that ``seen`` does not show although nothing was taken from there:
        no block of their colour and size is seen anywhere, and on their spot nothing is seen but, perhaps, a
        part of them (a tall stack in front hides them from the camera, wholly or partly). They stay in the
        scene, to be picked where they were."""
        def apart(thing, block) -> bool:
            return math.hypot(thing.x - block.x, thing.y - block.y) > FOOTPRINT_MM[block.size]

        def part_of(thing, block) -> bool:
            return thing.color == block.color and abs(thing.z - block.z) < HIDDEN_PART_MM

        return [b for b in self.blocks
                if not any(s.color == b.color and s.size == b.size for s in seen.blocks)
                and all(apart(t, b) for t in seen.blocks)
                and all(apart(d, b) or part_of(d, b) for d in seen.distractors)]

    def forget(self, block: Block) -> None:
        """Take ``block`` out of the scene: it was picked up, or it is not where it was seen."""
        self.detections = Detections(tuple(b for b in self.blocks if b != block), self.distractors)

    def clearance_z(self, carried_mm: float = 0.0) -> float:
        """Tip height (mm) at which the arm clears every block and object seen, carrying a block ``carried_mm``
        tall."""
        tops = [b.z for b in self.blocks] + [d.z for d in self.distractors]
        return max([MIN_TRAVEL_Z, *(t + carried_mm + TRAVEL_MARGIN_MM for t in tops)])

    def surface_at(self, x: float, y: float, radius: float = NEAR_MM) -> float:
        """Height (mm) of the highest thing seen within ``radius`` of (x, y); 0 for the bare board."""
        tops = [b.z for b in self.blocks if math.hypot(b.x - x, b.y - y) < radius]
        tops += [d.z for d in self.distractors if math.hypot(d.x - x, d.y - y) < radius + OBJECT_REACH_MM]
        return max(tops, default=0.0)

    def block_at(self, x: float, y: float, radius: float = NEAR_MM) -> Block | None:
        """The top block seen nearest (x, y) within ``radius`` mm, if any."""
        near = [b for b in self.blocks if math.hypot(b.x - x, b.y - y) < radius]
        return min(near, key=lambda b: math.hypot(b.x - x, b.y - y), default=None)

    def pieces(self, kind: str = "cube") -> list[Block]:
        """The top blocks seen (``kind`` cube), or the arches or semicircles seen, as pieces to move."""
        if kind == "cube":
            return list(self.blocks)
        return [piece(d) for d in self.distractors if d.kind == kind]

    def find(self, color: str, size: str, near=(0.0, 0.0), radius: float = math.inf, kind: str = "cube"
             ) -> Block | None:
        """The seen top block (or piece of ``kind``) of ``color`` and ``size`` nearest ``near`` (within
        ``radius`` mm)."""
        matches = [b for b in self.pieces(kind) if b.color == color and b.size == size
                   and math.hypot(b.x - near[0], b.y - near[1]) < radius]
        return min(matches, key=lambda b: math.hypot(b.x - near[0], b.y - near[1]), default=None)

    def placed(self, color: str, size: str, x: float, y: float, support_z: float, kind: str = "cube"
               ) -> Block | None:
        """The seen block (or piece of ``kind``) of ``color`` and ``size`` standing at (x, y) mm on a surface at
        ``support_z``, if any."""
        top = support_z + grip(kind, size).height
        near = [b for b in self.pieces(kind) if b.color == color and b.size == size
                and abs(b.z - top) < LEVEL_TOLERANCE_MM and math.hypot(b.x - x, b.y - y) < PLACE_TOLERANCE_MM]
        return min(near, key=lambda b: math.hypot(b.x - x, b.y - y), default=None)

    def reserved_at(self, x: float, y: float) -> bool:
        """True when (x, y) mm lies in one of the ``reserved`` circles."""
        return any(math.hypot(x - rx, y - ry) < r for rx, ry, r in self.reserved)

    def free_spot(self, size: str, candidates) -> tuple[float, float]:
        """The first of ``candidates`` (x, y mm) clear of everything seen and of the reserved spots. Raises
        RoutineError when none is."""
        r = FOOTPRINT_MM[size]
        things = [(b.x, b.y, FOOTPRINT_MM[b.size]) for b in self.blocks]
        things += [(d.x, d.y, OBJECT_FOOTPRINT_MM) for d in self.distractors] + self.reserved
        for x, y in candidates:
            if all(math.hypot(x - tx, y - ty) > r + tr + SPOT_GAP_MM for tx, ty, tr in things):
                return x, y
        raise RoutineError(f"no free spot on the board for a {size} block; clear some space")

    def staging(self, block: Block, x: float, y: float, support_z: float) -> tuple[float, float]:
        """(x, y) moved ``STAGING_MM`` away from the nearest block standing beside the target on the surface at
        ``support_z`` mm, so that a first placement of ``block`` off by the arm's error does not land on it."""
        top = support_z + CUBE_EDGE_MM[block.size]
        beside = [b for b in self.blocks if abs(b.z - top) < LEVEL_TOLERANCE_MM
                  and SAME_SPOT_MM < math.hypot(b.x - x, b.y - y) < CUBE_EDGE_MM[block.size] + CUBE_EDGE_MM[b.size]
                  and math.hypot(b.x - block.x, b.y - block.y) > SAME_SPOT_MM]
        if not beside:
            return x, y
        near = min(beside, key=lambda b: math.hypot(b.x - x, b.y - y))
        away = np.array([x - near.x, y - near.y])
        away *= STAGING_MM / np.linalg.norm(away)
        return x + float(away[0]), y + float(away[1])

    def obstacle(self, x: float, y: float, expected: float, block: Block, yaw: float | None = None
                 ) -> Block | None:
        """The seen block, other than ``block``, standing where ``block`` would stand at (x, y) above a surface
        at ``expected`` mm (nearest first), its faces along ``yaw`` (rad) or, when None, turned any way. Raises
        RoutineError when something that is not a block is there (an arch goes over what is there)."""
        half = CUBE_EDGE_MM[block.size] / 2.0
        near = [b for b in self.blocks if b.z > expected + STANDS_ABOVE_MM
                and (math.hypot(b.x - x, b.y - y) < half + CUBE_EDGE_MM[b.size] / 2.0 + OBSTACLE_MARGIN_MM
                     or _face_gap(b, x, y, half, yaw) < 0.0)
                and math.hypot(b.x - block.x, b.y - block.y) > SAME_BLOCK_MM]
        if near:
            return min(near, key=lambda b: math.hypot(b.x - x, b.y - y))
        if (block.kind != "arch" and self.surface_at(x, y) > expected + STANDS_ABOVE_MM
                and self.block_at(x, y) is None):
            raise RoutineError(f"the target ({x:.0f}, {y:.0f}) mm is taken by something that is not a block")
        return None
