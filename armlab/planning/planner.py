"""Pick and place from the camera's detections, as step routines (world frame, mm, rad, s).

A pick goes above the block at a height that clears everything seen, comes down along the gripper axis (slowly
for the last ``APPROACH_MM``), closes, and confirms the grasp by the finger opening before lifting. A place
goes the same way down onto whatever is below the target, releases and retreats. Every pose of a move is
solved by IK before the arm moves, so an unreachable target moves nothing and says why. Straight down is
tried first; near the edge of reach and on tall towers the gripper tilts, down to a horizontal side placement.

After each placement the camera is asked where the block landed (a fresh frame, detection off the state
machine's thread). From where the tip was sent to grasp and to release and where the block landed, the arm's
systematic tip error over the board is fitted (``Correction``, armlab/planning/correction.py) and taken off every
later target: the arm's joint offsets and sag are systematic, so a few placements remove most of them. Sorting,
whose zones need no precision, may skip that look (``confirm``) and look once after a pass instead. The sag
also lowers the tip: before grasping a block that stands on another, the camera measures how low the arm
stands there (armlab/vision/arm_height.py), so the fingers stay clear of the block below.

Travel moves are checked against everything seen and go round a tall stack when it is in the way
(armlab/planning/routes.py).

``transfer`` adds recovery: a missed grasp or a dropped block is retried after looking again; a target taken by
another block gets that block moved to a free spot first.

Besides cubes the planner moves arches and semicircles (``piece``), held by their two ends (``Grip``). A block
seen once and hidden later (a tall stack in front of it) stays in the scene where it was seen until it is picked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from armlab.errors import RouteBlockedError, UnreachableError
from armlab.kinematics.arm_shape import PAD_BEYOND_TIP_MM
from armlab.kinematics.fk import fk_pox
from armlab.kinematics.grasp import CUBE_PERIOD, GraspPlan, face_aligned_roll, plan_grasp
from armlab.kinematics.ik import solve_ik
from armlab.kinematics.pose import approach_angles
from armlab.planning.correction import Correction, Sample, pad_axis
from armlab.planning.motion import current_joints, move_to, set_gripper
from armlab.planning.routes import PASS_OVER_MM, hub_route, obstruction, rise_first
from armlab.station.routines import Routine, RoutineError, Until
from armlab.vision.arm_height import height_error
from armlab.vision.blocks import Block, Detections, Distractor

EDGE_MM = {"large": 38.0, "small": 25.0}
"""Block edge (mm) by size class."""
GRASP_DEPTH_MM = {"large": 14.0, "small": 7.0}
"""How far below a block's top face the tip goes to grasp it (mm); leaves room for the arm's sag."""
RETRY_DEPTH_MM = (0.0, 5.0, -4.0)
"""Extra grasp depth on the first, second and third attempt (mm)."""
UNSEEN_SAG_MM = 15.0
"""The worst an RX200 sags (mm) at ``FULL_REACH_MM``: how low the arm is taken to stand there when the camera
cannot see its wrist to measure it (beyond the image, or hidden under the arm's own links)."""
FULL_REACH_MM = 450.0
"""Horizontal reach (mm from the waist axis) of the board's far edge, where the arm sags most. The gravity torque
at the shoulder, and so the sag, grows with reach: an unseen arm is taken to sag ``UNSEEN_SAG_MM`` in proportion
to its reach (a folded arm near the base sags a few mm; assuming the worst there lifts the fingers off a small
block)."""
STANDS_ON_MM = 5.0
"""A block whose bottom is seen this far above the board stands on something."""
FINGER_CLEARANCE_MM = 3.0
"""Gap (mm) kept between the finger pads and what a block being grasped stands on."""
GRASP_PRESSURE = 0.0
"""Gripper effort (0…1) when grasping: the lowest, so the fingers close slowly onto the block."""
GRASP_TOLERANCE_MM = 5.0
"""A grasp is confirmed when the fingers stall within this of the block's edge (mm)."""
APPROACH_MM = 45.0
"""Distance along the gripper axis covered slowly before a grasp or a release (mm)."""
OVER_MARGIN_MM = 5.0
"""How much higher (mm) than the least that clears it a route over something in the way goes."""
TRAVEL_MARGIN_MM = 35.0
"""Height above everything seen (and the held block) at which the arm travels (mm)."""
MIN_TRAVEL_Z = 90.0
HIGH_STEP_MM = 20.0
"""Step (mm) by which the travel pose comes down when the travel height is out of reach."""
RELEASE_ATTEMPTS = 3
RELEASE_MARGIN_MM = 8.0
"""A release is done once the fingers are this much wider than the block (mm)."""
RELEASE_CLEARANCE_MM = 4.0
"""Gap left under a block when it is released (mm)."""

FRAME_TIMEOUT = 10.0
"""Longest wait (s) for a camera frame."""
DETECT_TIMEOUT = 120.0
"""Longest wait (s) for a detection (a fast simulated clock on a loaded machine makes them look slow)."""
TILT_STEP = math.radians(6.0)
"""Pitch step (rad) by which an approach tilts when the straight one is out of reach."""
FLOOR_TIP_Z = 3.0
"""Lowest tip height commanded (mm)."""
LOOK_TIP = (0.0, 80.0, 200.0)
"""Where the tip waits while the camera looks: high over the arm's mount, out of the board's view (mm)."""
STILL_MM = 5.0
"""A block seen again this close to where it was (mm) after a missed grasp has not moved: the arm missed it."""
PLACE_TOLERANCE_MM = 30.0
"""How far from its target a placed block may be found and still count as placed (mm)."""
RELOCATE_MM = 80.0
"""How far from where it was last seen (or from its target) a block is looked for again after a failure (mm)."""
STAGING_MM = 8.0
"""How far from its target, away from the nearest neighbour, a precise placement first sets its block (mm)."""
STAGE_ABOVE_MM = 6.0
"""Spread of the expected arm error (mm, at pick and target together) above which a precise placement is
staged."""
NUDGES = 2
"""How many times a precise placement sets a block again to bring it within the precision asked."""
LEARN_MIN_DOWN = math.cos(math.radians(30.0))
"""Placements are learned from when the gripper axis was within 30° of straight down (its downward component)."""
OBSTACLE_MARGIN_MM = 5.0
"""A block closer to a target than the two half edges plus this (mm) is in the way; so is one whose face comes
within the placed block's half diagonal of the target (a turned block's corner)."""
HIDDEN_PART_MM = 6.0
"""A distractor of a hidden block's colour seen on its spot this close to its top's height (mm) is the part of
it left in view."""
FOOTPRINT_MM = {"large": 28.0, "small": 20.0}
"""Radius (mm) of a circle around a block that keeps other blocks and fingers off it."""


@dataclass(frozen=True)
class Grip:
    """How a piece is held (mm): width between the fingers, height, how far below its top the tip goes to
    grasp it, and the gap left under it when it is released."""

    width: float
    height: float
    depth: float
    clearance: float = RELEASE_CLEARANCE_MM


PIECES = {"arch": Grip(38.0, 38.0, 6.0, 8.0), "semicircle": Grip(38.0, 22.0, 8.0, 8.0)}
"""The large arch and semicircle, each held by its two ends. Both are held high and let go higher than a cube:
the fingertips then stay above the semicircle under an arch, and above the arch under a semicircle, whose ends
are flush with the fingers' (the arm's sag makes every grasp deeper than sent)."""


def grip(kind: str, size: str) -> Grip:
    """How a piece of ``kind`` (cube, arch, semicircle) and ``size`` is held."""
    if kind == "cube":
        return Grip(EDGE_MM[size], EDGE_MM[size], GRASP_DEPTH_MM[size])
    return PIECES[kind]


def unseen_sag(x: float, y: float) -> float:
    """How low (mm) the arm is taken to stand over (x, y) (world mm) when the camera cannot measure it."""
    return UNSEEN_SAG_MM * min(1.0, math.hypot(x, y) / FULL_REACH_MM)


class PlanningError(RoutineError):
    """A pick or place went wrong in a way a retry may fix; the message says what and where."""


class GraspMissed(PlanningError):
    """The fingers closed without the block between them; ``finger_yaw`` (rad, world) is the direction they
    closed along."""

    def __init__(self, message: str, finger_yaw: float):
        super().__init__(message)
        self.finger_yaw = finger_yaw


class BlockDropped(PlanningError):
    """The block left the gripper, or did not end up where it was placed."""


@dataclass(frozen=True)
class Settings:
    """Speeds of the planner's moves (rad/s of the joint moving most) and the steepest tilt allowed."""

    travel_speed: float = 2.2
    approach_speed: float = 0.9
    min_pitch: float = 0.0


@dataclass(frozen=True)
class Held:
    """The block in the gripper: colour, size, width between the fingers (mm), the tip's height above its
    bottom face (mm), and how it was grasped: where it was seen (x, y mm), where the tip was sent (x, y, z) and
    the pad axis then (for the ``Correction``); and its kind (cube, arch, semicircle)."""

    color: str
    size: str
    edge: float
    hold_mm: float
    seen: np.ndarray
    grasp: np.ndarray
    pad: np.ndarray
    kind: str = "cube"


@dataclass(frozen=True)
class Release:
    """A block set down: where the tip was sent (x, y, z mm), the pad axis then (None when the gripper was
    tilted, which the ``Correction`` does not model, or the piece was not a cube), and the block it held."""

    sent: np.ndarray
    pad: np.ndarray | None
    held: Held


@dataclass(frozen=True)
class Path:
    """Joint poses (rad) of one approach, from the travel pose down to the final one; ``slow`` of them at the
    approach speed."""

    poses: tuple[np.ndarray, ...]
    slow: int = 1


def _look_pose() -> np.ndarray:
    return solve_ik(LOOK_TIP, math.pi / 2).best


LOOK = _look_pose()
"""Joint angles (rad) of the pose the arm takes while the camera looks."""


def piece(distractor: Distractor) -> Block:
    """The arch or semicircle ``distractor`` as a piece to move, its yaw the finger axis holding it by its ends
    (along a semicircle's ridge, across an arch's span)."""
    yaw = distractor.yaw_deg + (90.0 if distractor.kind == "arch" else 0.0)
    return Block(distractor.color, "large", distractor.x, distractor.y, distractor.z, yaw, 0, distractor.confidence,
                 PIECES[distractor.kind].width, distractor.kind)


def _face_gap(block: Block, x: float, y: float, half: float, yaw: float | None) -> float:
    """Horizontal gap (mm, negative: overlap) between ``block``'s top face and a square of half edge ``half``
    centred on (x, y) with its sides along ``yaw`` (rad); when ``yaw`` is None, the circle the square sweeps
    turned any way. Squares: the widest separation along the four side directions."""
    d = np.array([x - block.x, y - block.y])
    b_half = block.edge_mm / 2.0
    a = math.radians(block.yaw_deg)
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


def straight_approach(x: float, y: float, z: float, yaw: float, current, face_period: float = CUBE_PERIOD,
                      min_pitch: float = 0.0) -> tuple[GraspPlan, np.ndarray, np.ndarray]:
    """The steepest pose at (x, y, z) mm with the fingers along ``yaw`` rad whose approach ``APPROACH_MM`` back
    along the gripper axis is reachable too: (grasp plan, approach joints rad, unit gripper axis). Raises
    UnreachableError saying why, before anything moves."""
    first = plan_grasp(x, y, z, yaw, current, min_pitch=min_pitch, face_period=face_period)
    if not first.ok:
        raise UnreachableError(f"cannot reach ({x:.0f}, {y:.0f}, {z:.0f}) mm: {first.reason}; nothing moved")
    heading = math.atan2(y, x)
    target = np.array([x, y, z])
    pitch = first.pitch
    while pitch >= min_pitch - 1e-9:
        roll = face_aligned_roll(heading, pitch, yaw, face_period)
        final = solve_ik(target, pitch, roll, current=current)
        axis = np.array([math.cos(pitch) * math.cos(heading), math.cos(pitch) * math.sin(heading), -math.sin(pitch)])
        if final.ok:
            pre = solve_ik(target - APPROACH_MM * axis, pitch, roll, current=final.best)
            if pre.ok:
                return GraspPlan(final.best, pitch, roll), pre.best, axis
        pitch -= TILT_STEP
    raise UnreachableError(f"no straight approach to ({x:.0f}, {y:.0f}, {z:.0f}) mm at any pitch from "
                           f"{math.degrees(first.pitch):.0f}° down; nothing moved")


class Planner:
    """Pick and place for one station, keeping what the camera saw last (``scene``), the held block and the
    learned ``correction``; ``reserved`` (x, y, radius mm) are spots ``free_spot`` never offers and a failed
    move never takes its block back from."""

    def __init__(self, station, settings: Settings | None = None, correction: Correction | None = None):
        self.station = station
        self.settings = settings or Settings()
        self.correction = correction or Correction()
        self.scene = Detections()
        self.held: Held | None = None
        self.reserved: list[tuple[float, float, float]] = []

    # --- seeing -------------------------------------------------------------------------------------------------

    def look(self) -> Routine:
        """Take the arm out of the camera's view, detect on a frame taken after it stopped; returns Detections."""
        station = self.station
        if np.max(np.abs(current_joints(station) - LOOK)) > 0.05:
            yield from self._lift()
            yield from self._withdraw()
            yield from move_to(station, LOOK, self.settings.travel_speed)
        perception = self.station.perception
        seen = yield from self._on_new_frame(lambda frame, _: perception.detect(frame), "block detection")
        self.scene = Detections(seen.blocks + tuple(self._still_hidden(seen)), seen.distractors)
        return self.scene

    def _still_hidden(self, seen: Detections) -> list[Block]:
        """Blocks known from earlier looks that ``seen`` does not show although nothing was taken from there:
        no block of their colour and size is seen anywhere, and on their spot nothing is seen but, perhaps, a
        part of them (a tall stack in front hides them from the camera, wholly or partly). They stay in the
        scene, to be picked where they were."""
        def apart(thing, block) -> bool:
            return math.hypot(thing.x - block.x, thing.y - block.y) > FOOTPRINT_MM[block.size]

        def part_of(thing, block) -> bool:
            return thing.color == block.color and abs(thing.z - block.z) < HIDDEN_PART_MM

        return [b for b in self.scene.blocks
                if not any(s.color == b.color and s.size == b.size for s in seen.blocks)
                and all(apart(t, b) for t in seen.blocks)
                and all(apart(d, b) or part_of(d, b) for d in seen.distractors)]

    def _forget(self, block: Block) -> None:
        """Take ``block`` out of the scene: it was picked up, or it is not where it was seen."""
        self.scene = Detections(tuple(b for b in self.scene.blocks if b != block), self.scene.distractors)

    def clearance_z(self) -> float:
        """Tip height (mm) at which the arm clears every block and object seen, carrying what it holds."""
        tops = [b.z for b in self.scene.blocks] + [d.z for d in self.scene.distractors]
        held = self.held.edge if self.held else 0.0
        return max([MIN_TRAVEL_Z, *(t + held + TRAVEL_MARGIN_MM for t in tops)])

    def surface_at(self, x: float, y: float, radius: float = 30.0) -> float:
        """Height (mm) of the highest thing seen within ``radius`` of (x, y); 0 for the bare board."""
        tops = [b.z for b in self.scene.blocks if math.hypot(b.x - x, b.y - y) < radius]
        tops += [d.z for d in self.scene.distractors if math.hypot(d.x - x, d.y - y) < radius + 10.0]
        return max(tops, default=0.0)

    def block_at(self, x: float, y: float, radius: float = 30.0) -> Block | None:
        """The top block seen nearest (x, y) within ``radius`` mm, if any."""
        near = [b for b in self.scene.blocks if math.hypot(b.x - x, b.y - y) < radius]
        return min(near, key=lambda b: math.hypot(b.x - x, b.y - y), default=None)

    def pieces(self, kind: str = "cube") -> list[Block]:
        """The top blocks seen (``kind`` cube), or the arches or semicircles seen, as pieces to move."""
        if kind == "cube":
            return list(self.scene.blocks)
        return [piece(d) for d in self.scene.distractors if d.kind == kind]

    def _reserved_at(self, x: float, y: float) -> bool:
        """True when (x, y) mm lies in one of the ``reserved`` circles."""
        return any(math.hypot(x - rx, y - ry) < r for rx, ry, r in self.reserved)

    def free_spot(self, size: str, candidates) -> tuple[float, float]:
        """The first of ``candidates`` (x, y mm) clear of everything seen and of the reserved spots."""
        r = FOOTPRINT_MM[size]
        things = [(b.x, b.y, FOOTPRINT_MM[b.size]) for b in self.scene.blocks]
        things += [(d.x, d.y, 35.0) for d in self.scene.distractors] + self.reserved
        for x, y in candidates:
            if all(math.hypot(x - tx, y - ty) > r + tr + 12.0 for tx, ty, tr in things):
                return x, y
        raise RoutineError(f"no free spot on the board for a {size} block; clear some space")

    # --- paths ----------------------------------------------------------------------------------------------------

    def path_to(self, x: float, y: float, z: float, yaw: float, face_period: float = CUBE_PERIOD,
                travel_z: float | None = None) -> Path:
        """IK-checked poses to put the tip at (x, y, z) mm with the fingers along ``yaw`` rad: from a travel
        pose at ``travel_z`` (default: clearance) down along the gripper axis. Raises UnreachableError."""
        final, pre, axis = straight_approach(x, y, z, yaw, current_joints(self.station), face_period,
                                             self.settings.min_pitch)
        target = np.array([x, y, z])
        poses = [pre, final.q]
        travel_z = self.clearance_z() if travel_z is None else travel_z
        above = target - APPROACH_MM * axis
        for z_high in np.arange(travel_z, above[2] + 5.0, -HIGH_STEP_MM):  # as high as reachable, up to travel
            high = solve_ik((above[0], above[1], z_high), final.pitch, final.roll, current=pre)
            if high.ok:
                poses.insert(0, high.best)
                break
        return Path(tuple(poses))

    def check_reachable(self, x: float, y: float, z: float) -> None:
        """Raise UnreachableError (before anything moves) when no approach puts the tip at (x, y, z) mm."""
        straight_approach(x, y, z, math.atan2(y, x) + math.pi / 2, current_joints(self.station),
                          min_pitch=self.settings.min_pitch)

    def _follow(self, path: Path) -> Routine:
        """Go down a path: travel to its first pose (round what stands in the way), fast to the next ones, at
        the approach speed for the last ``slow``."""
        n = len(path.poses)
        for i, q in enumerate(path.poses):
            speed = self.settings.approach_speed if i >= n - path.slow else self.settings.travel_speed
            if i == 0:
                yield from self._turn_toward(q)
            yield from move_to(self.station, q, speed)

    def _turn_toward(self, q) -> Routine:
        """Before travelling to ``q``: when the way there passes something standing taller than the tip will
        be, rise first, or else go round by the waist axis (``routes``). Raises RouteBlockedError (before
        moving) when both ways are blocked too."""
        current = np.array(current_joints(self.station), dtype=float)
        things = [*self.scene.blocks, *self.scene.distractors]
        hanging = self.held.hold_mm if self.held else 0.0
        thing = obstruction(current, q, things, hanging)
        if thing is None:
            return
        goal = np.asarray(q, dtype=float)
        over = thing.z + PASS_OVER_MM + hanging + OVER_MARGIN_MM
        for way in (rise_first(current, goal, over), hub_route(current, goal)):
            route = [current, *way, goal]
            if all(obstruction(a, b, things, hanging) is None for a, b in pairwise(route)):
                for pose in route[1:-1]:
                    yield from move_to(self.station, pose, self.settings.travel_speed)
                return
        end = fk_pox(goal)[:3, 3]
        raise RouteBlockedError(f"the way to ({end[0]:.0f}, {end[1]:.0f}, {end[2]:.0f}) mm is blocked by "
                                f"something {thing.z:.0f} mm tall at ({thing.x:.0f}, {thing.y:.0f}); nothing moved")

    def _retreat(self, path: Path) -> Routine:
        """Come back up a path (all but its last pose, in reverse)."""
        for i, q in enumerate(reversed(path.poses[:-1])):
            yield from move_to(self.station, q, self.settings.approach_speed if i == 0 else self.settings.travel_speed)

    def _withdraw(self) -> Routine:
        """From above something taller than the look pose, first come back over the mount at the same height,
        so that the way down to the look pose cannot sweep through a tall tower."""
        q = current_joints(self.station)
        T = fk_pox(q)
        if T[2, 3] <= LOOK_TIP[2] + 20.0:
            return
        back = solve_ik((LOOK_TIP[0], LOOK_TIP[1], T[2, 3]), math.pi / 2, current=q)
        if back.ok:
            yield from move_to(self.station, back.best, self.settings.travel_speed)

    def _lift(self) -> Routine:
        """Straight up from where the tip is to the travel height, if it is lower (and that is reachable)."""
        q = current_joints(self.station)
        T = fk_pox(q)
        z = self.clearance_z()
        if T[2, 3] >= z - 5.0:
            return
        pitch, roll = approach_angles(T)
        up = solve_ik((T[0, 3], T[1, 3], z), pitch, roll, current=q)
        if up.ok:
            yield from move_to(self.station, up.best, self.settings.approach_speed)

    # --- pick and place ---------------------------------------------------------------------------------------------

    def pick(self, block: Block, extra_depth: float = 0.0, finger_yaw: float | None = None) -> Routine:
        """Grasp ``block`` (a detection) and lift it; returns ``Held``. The fingers close across the block's
        faces turning the wrist least, or along ``finger_yaw`` (rad) when given (to keep off neighbours). For a
        block standing on another, the camera measures at the approach how low the arm stands (it sags most at
        full reach; ``unseen_sag`` when it cannot see), and the tip goes no lower than keeps the finger pads
        clear of what is under it.
        Raises GraspMissed when the fingers close on nothing of its size (they open again and the arm goes back
        up first)."""
        if self.held is not None:
            raise RoutineError(f"already holding a {self.held.color} block; place it first")
        held_by = grip(block.kind, block.size)
        edge, height = held_by.width, held_by.height
        z = max(FLOOR_TIP_Z, block.z - held_by.depth - extra_depth)
        x, y = self.correction.command(block.x, block.y, z)
        yaw, period = math.radians(block.yaw_deg), CUBE_PERIOD if block.kind == "cube" else math.pi
        if finger_yaw is not None:
            yaw, period = finger_yaw, math.pi
        path = self.path_to(x, y, z, yaw, period)
        if self.station.arm.gripper_status != "open":
            yield from set_gripper(self.station, "open")
        yield from self._follow(Path(path.poses[:-1], slow=0))
        if block.z - height > STANDS_ON_MM:  # the fingers must not reach what it stands on
            lowest = block.z - height + PAD_BEYOND_TIP_MM + FINGER_CLEARANCE_MM
            error = yield from self.height_error()
            if error is None:
                error = -unseen_sag(x, y)
            higher = None if z + error >= lowest else self._retargeted(path.poses[-1], x, y, lowest - error)
            if higher is not None:
                self.station.machine.say(f"the arm stands {-error:.0f} mm low here: grasping higher")
                z, path = lowest - error, Path((*path.poses[:-1], higher))
        yield from move_to(self.station, path.poses[-1], self.settings.approach_speed)
        yield from set_gripper(self.station, "closed", GRASP_PRESSURE)
        arm = self.station.arm
        self._forget(block)
        if not arm.grasp_confirmed(edge - GRASP_TOLERANCE_MM, edge + GRASP_TOLERANCE_MM):
            opening = arm.gripper_opening_mm or 0.0
            fingers = fk_pox(path.poses[-1])[:2, 1]
            yield from set_gripper(self.station, "open")
            yield from self._retreat(path)
            raise GraspMissed(f"missed the {block.color} {block.size} block at ({block.x:.0f}, {block.y:.0f}) mm: "
                              f"the fingers closed to {opening:.0f} mm, expected {edge:.0f} ± "
                              f"{GRASP_TOLERANCE_MM:.0f} mm", math.atan2(fingers[1], fingers[0]))
        self.held = Held(block.color, block.size, edge, z - (block.z - height), np.array([block.x, block.y]),
                         np.array([x, y, z]), pad_axis(fk_pox(path.poses[-1])), block.kind)
        yield from self._retreat(path)
        return self.held

    def height_error(self) -> Routine:
        """How much higher (mm) the arm stands than its encoders say, seen on a frame taken after it stopped
        (``vision.arm_height``); None when the camera cannot tell."""
        return (yield from self._on_new_frame(height_error, "measuring the arm's height"))

    def _on_new_frame(self, analyse, what: str) -> Routine:
        """``analyse(frame, calibration)`` of the first camera frame taken from now, off the state machine's
        thread; returns its result and raises what it raised."""
        station, after = self.station, self.station.clock.now()

        def on_frame():
            frame = station.camera.read(FRAME_TIMEOUT)
            while frame.timestamp < after:
                frame = station.camera.read(FRAME_TIMEOUT)
            return analyse(frame, station.calibration)

        job = station.run_job(on_frame)
        yield Until(job.done, DETECT_TIMEOUT, what)
        if job.exception() is not None:
            raise job.exception()
        return job.result()

    @staticmethod
    def _retargeted(q, x: float, y: float, z: float) -> np.ndarray | None:
        """Joint angles (rad) of pose ``q``'s pitch and roll with the tip at (x, y, z) mm instead; None when
        out of reach."""
        pitch, roll = approach_angles(fk_pox(q))
        solution = solve_ik((x, y, z), pitch, roll, current=q)
        return solution.best if solution.ok else None

    def place(self, x: float, y: float, support_z: float, finger_yaw: float | None = None) -> Routine:
        """Set the held block down centred on (x, y) mm onto a surface at ``support_z`` mm, release it and
        retreat; returns the ``Release``. ``finger_yaw`` (rad) fixes the finger axis (so the
        fingers keep off neighbours); by default the wrist turns least. Raises BlockDropped if the block has
        left the gripper on the way."""
        held = self.held
        if held is None:
            raise RoutineError("nothing in the gripper to place")
        z = support_z + held.hold_mm + grip(held.kind, held.size).clearance
        sx, sy = self.correction.command(x, y, z)
        yaw, period = (finger_yaw, math.pi) if finger_yaw is not None else (math.atan2(sy, sx), CUBE_PERIOD)
        path = self.path_to(sx, sy, z, yaw, period)
        yield from self._follow(Path(path.poses[:-1], slow=0))
        if self.station.arm.gripper_status != "holding":
            self.held = None
            yield from set_gripper(self.station, "open")
            raise BlockDropped(f"the {held.color} {held.size} block fell out of the gripper on the way to "
                               f"({x:.0f}, {y:.0f}) mm")
        yield from move_to(self.station, path.poses[-1], self.settings.approach_speed)
        yield from self._release(held)
        self.held = None
        yield from self._retreat(path)
        T = fk_pox(path.poses[-1])
        learn = -T[2, 0] > LEARN_MIN_DOWN and held.kind == "cube"  # an arch slides onto what it goes over
        return Release(np.array([sx, sy, z]), pad_axis(T) if learn else None, held)

    def _release(self, held: Held) -> Routine:
        """Open until the fingers read clear of the block (an opening that stalls is commanded again); if they
        never do, say so and go on: the camera then tells whether the block was let go."""
        arm = self.station.arm
        for _ in range(RELEASE_ATTEMPTS):
            yield from set_gripper(self.station, "open")
            if (arm.gripper_opening_mm or 0.0) >= held.edge + RELEASE_MARGIN_MM:
                return
        self.station.machine.say(f"the gripper reads {arm.gripper_opening_mm or 0.0:.0f} mm after opening on the "
                                 f"{held.color} block ({arm.gripper_status}); checking with the camera")

    def confirm(self, x: float, y: float, support_z: float, release: Release, measured: bool = False
                ) -> Routine:
        """Look, find the block of ``release`` near (x, y) on ``support_z``, learn the arm's error from where it
        landed (``measured``: see ``Correction.learn``); returns the Block. Raises BlockDropped when it is not
        there (fallen, toppled)."""
        color, size, kind = release.held.color, release.held.size, release.held.kind
        yield from self.look()
        block = self.placed(color, size, x, y, support_z, kind)
        if block is None:
            seen = self.find(color, size, near=(x, y), kind=kind)
            where = f"; nearest seen at ({seen.x:.0f}, {seen.y:.0f}, {seen.z:.0f}) mm" if seen else ""
            raise BlockDropped(f"the {color} {size} block is not at ({x:.0f}, {y:.0f}) mm on a {support_z:.0f} mm "
                               f"surface after placing it (it fell or toppled){where}")
        held = release.held
        if release.pad is not None:
            self.correction.learn(Sample(release.sent, np.array([block.x, block.y]), release.pad, held.seen,
                                         held.grasp, held.pad), measured)
        return block

    def placed(self, color: str, size: str, x: float, y: float, support_z: float, kind: str = "cube"
               ) -> Block | None:
        """The seen block (or piece of ``kind``) of ``color`` and ``size`` standing at (x, y) mm on a surface at
        ``support_z``, if any."""
        top = support_z + grip(kind, size).height
        near = [b for b in self.pieces(kind) if b.color == color and b.size == size and abs(b.z - top) < 12.0
                and math.hypot(b.x - x, b.y - y) < PLACE_TOLERANCE_MM]
        return min(near, key=lambda b: math.hypot(b.x - x, b.y - y), default=None)

    def transfer(self, block: Block, x: float, y: float, support_z: float | None = None,
                 finger_yaw: float | None = None, spare_spots=(), attempts: int = 3,
                 precision_mm: float | None = None, confirm: bool = True) -> Routine:
        """Move ``block`` onto (x, y) mm on a surface at ``support_z`` (default: what is there now), recovering
        from a missed grasp, a dropped block and a target taken by another block (moved to the first free spot
        of ``spare_spots`` first); returns the placed Block as seen afterwards. Without ``confirm`` the camera
        is not asked where the block landed (nothing is learned, the scene is not updated) and None is returned.

        With ``precision_mm``, while the arm's error is still uncertain (``STAGE_ABOVE_MM``), the block is first
        set down ``STAGING_MM`` away from its nearest neighbour. Then, while it stands further than
        ``precision_mm`` from the target, it is picked up where it landed and set down again (at most ``NUDGES``
        times): a re-grasp next to the target carries the same arm error at pick and place, so only the learned
        correction's remainder is left."""
        expected = self.surface_at(x, y) if support_z is None else support_z
        below = self.block_at(x, y)
        if below is not None and expected > 0 and abs(below.z - expected) < 12.0:
            x, y = below.x, below.y  # stack on the block as it stands, not on the nominal spot
        held_by = grip(block.kind, block.size)
        height = held_by.height
        self.check_reachable(x, y, expected + height - held_by.depth + held_by.clearance)
        if precision_mm is None:
            return (yield from self._move(block, x, y, expected, finger_yaw, spare_spots, attempts,
                                          confirm=confirm))
        spread = math.hypot(self.correction.uncertainty_mm(block.x, block.y, block.z),
                            self.correction.uncertainty_mm(x, y, expected + height))
        sx, sy = self._staging(block, x, y, expected) if spread > STAGE_ABOVE_MM else (x, y)
        placed = yield from self._move(block, sx, sy, expected, finger_yaw, spare_spots, attempts, nominal=(x, y))
        for _ in range(NUDGES):
            off = math.hypot(placed.x - x, placed.y - y)
            if off <= precision_mm:
                break
            self.station.machine.say(f"the {placed.color} block stands {off:.0f} mm from ({x:.0f}, {y:.0f}): "
                                     "setting it again")
            placed = yield from self._move(placed, x, y, expected, finger_yaw, spare_spots, attempts, finger_yaw)
        return placed

    def _staging(self, block: Block, x: float, y: float, support_z: float) -> tuple[float, float]:
        """(x, y) moved ``STAGING_MM`` away from the nearest block standing beside the target on the same
        surface, so that a first placement off by the arm's error does not land on it."""
        top = support_z + EDGE_MM[block.size]
        beside = [b for b in self.scene.blocks if abs(b.z - top) < 12.0 and 1.0 < math.hypot(b.x - x, b.y - y)
                  < EDGE_MM[block.size] + EDGE_MM[b.size] and math.hypot(b.x - block.x, b.y - block.y) > 1.0]
        if not beside:
            return x, y
        near = min(beside, key=lambda b: math.hypot(b.x - x, b.y - y))
        away = np.array([x - near.x, y - near.y])
        away *= STAGING_MM / np.linalg.norm(away)
        return x + float(away[0]), y + float(away[1])

    def _move(self, block: Block, x: float, y: float, expected: float, finger_yaw: float | None, spare_spots,
              attempts: int, pick_yaw: float | None = None, nominal=None, confirm: bool = True) -> Routine:
        """One pick and place of ``block`` onto (x, y) on a surface at ``expected`` mm, retried ``attempts``
        times; ``pick_yaw`` fixes the finger axis of the grasp (rad). Without it, a cube whose grasp missed and
        that is seen where it was is taken across its other pair of faces next: the tip's error across the
        fingers, which they do not take up, becomes one along them, which they do. Held centred then, it is set
        straight back down and seen (``_set_back``) before it is taken across the usual faces again. Blocks in
        the way at (x, y), or at the ``nominal`` target a staged placement is near, are moved aside first.
        Returns the placed Block as seen (None without ``confirm``)."""
        spots = [(x, y)] if nominal is None else [(x, y), nominal]
        last: PlanningError | None = None
        turn_on_miss, turned = pick_yaw is None and block.kind == "cube", False
        for attempt in range(attempts):
            try:
                obstacle = next(filter(None, (self._obstacle(*p, expected, block, finger_yaw) for p in spots)),
                                None)
                if obstacle is not None:
                    yield from self._clear(obstacle, spare_spots)
                    continue
                if self.held is None:
                    yield from self.pick(block, RETRY_DEPTH_MM[attempt % len(RETRY_DEPTH_MM)], pick_yaw)
                    if turned:
                        block = yield from self._set_back(block)
                        pick_yaw, turned = None, False
                        yield from self.pick(block)
                release = yield from self.place(x, y, expected, finger_yaw)
                return (yield from self.confirm(x, y, expected, release)) if confirm else None
            except PlanningError as error:
                last = error
                self.station.machine.say(f"{error}; looking again")
                yield from self.look()
                placed = self.placed(block.color, block.size, x, y, expected, block.kind)
                if placed is not None:
                    return placed
                found = (self.find(block.color, block.size, (block.x, block.y), RELOCATE_MM, block.kind)
                         or self.find(block.color, block.size, (x, y), RELOCATE_MM, block.kind))
                if found is None:
                    raise RoutineError(f"{error}; the block is no longer seen") from error
                if self._reserved_at(found.x, found.y):
                    raise RoutineError(f"{error}; it now lies at ({found.x:.0f}, {found.y:.0f}) mm, in a reserved "
                                       "spot no block is taken from") from error
                if (isinstance(error, GraspMissed) and turn_on_miss
                        and math.hypot(found.x - block.x, found.y - block.y) < STILL_MM):
                    pick_yaw, turned = error.finger_yaw + math.pi / 2.0, True
                block = found
        raise RoutineError(f"gave up moving the {block.color} {block.size} block after {attempts} attempts: {last}")

    def _set_back(self, block: Block) -> Routine:
        """Set the held ``block`` straight back down where it was seen and look; returns it as seen. Taken
        across its other faces after a miss, it was held centred on the tip along the arm's reach, so where it
        lands shows the error along the reach, which grasps across the reach cancel out of every landing and
        the correction has not seen: that landing is learned as measured."""
        support = block.z - grip(block.kind, block.size).height
        release = yield from self.place(block.x, block.y, support)
        return (yield from self.confirm(block.x, block.y, support, release, measured=True))

    def _obstacle(self, x: float, y: float, expected: float, block: Block, yaw: float | None = None
                  ) -> Block | None:
        """The seen block, other than ``block``, standing where ``block`` would stand at (x, y) above a surface
        at ``expected`` mm (nearest first), its faces along ``yaw`` (rad) or, when None, turned any way. Raises
        RoutineError when something that is not a block is there (an arch goes over what is there)."""
        half = EDGE_MM[block.size] / 2.0
        near = [b for b in self.scene.blocks if b.z > expected + 10.0
                and (math.hypot(b.x - x, b.y - y) < half + EDGE_MM[b.size] / 2.0 + OBSTACLE_MARGIN_MM
                     or _face_gap(b, x, y, half, yaw) < 0.0)
                and math.hypot(b.x - block.x, b.y - block.y) > 2.0]
        if near:
            return min(near, key=lambda b: math.hypot(b.x - x, b.y - y))
        if block.kind != "arch" and self.surface_at(x, y) > expected + 10.0 and self.block_at(x, y) is None:
            raise RoutineError(f"the target ({x:.0f}, {y:.0f}) mm is taken by something that is not a block")
        return None

    def _clear(self, occupant: Block, spare_spots) -> Routine:
        """Move ``occupant`` (in the way of a target) to a free spot and look again."""
        self.station.machine.say(f"a {occupant.color} block at ({occupant.x:.0f}, {occupant.y:.0f}) is in the way: "
                                 "moving it aside")
        spot = self.free_spot(occupant.size, spare_spots)
        yield from self.transfer(occupant, *spot, support_z=0.0, attempts=2)
        yield from self.look()

    def find(self, color: str, size: str, near=(0.0, 0.0), radius: float = math.inf, kind: str = "cube"
             ) -> Block | None:
        """The seen top block (or piece of ``kind``) of ``color`` and ``size`` nearest ``near`` (within
        ``radius`` mm)."""
        matches = [b for b in self.pieces(kind) if b.color == color and b.size == size
                   and math.hypot(b.x - near[0], b.y - near[1]) < radius]
        return min(matches, key=lambda b: math.hypot(b.x - near[0], b.y - near[1]), default=None)
