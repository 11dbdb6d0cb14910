"""Pick and place from the camera's detections, as step routines (world frame, mm, rad, s).

A pick goes above the block at a height that clears everything seen, comes down along the gripper axis (slowly
for the last ``APPROACH_MM``), closes, and confirms the grasp by the finger opening before lifting. A place
goes the same way down onto whatever is below the target, releases and retreats. Every pose of a move is
solved by IK before the arm moves, so an unreachable target moves nothing and says why
(armlab/planning/approach.py). What the camera saw is kept in the planner's ``Scene``
(armlab/planning/scene.py).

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

Besides cubes the planner moves arches and semicircles (``Scene.pieces``), held by their two ends (``Grip``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass
from itertools import pairwise
from typing import TYPE_CHECKING

import numpy as np

from armlab.errors import RouteBlockedError
from armlab.kinematics.arm_shape import PAD_BEYOND_TIP_MM
from armlab.kinematics.fk import fk_pox
from armlab.kinematics.grasp import CUBE_PERIOD
from armlab.kinematics.ik import solve_ik
from armlab.kinematics.pose import approach_angles
from armlab.planning.approach import LOOK, LOOK_TIP, Path, check_reachable, grip, path_to, retargeted, unseen_sag
from armlab.planning.correction import Correction, Sample, pad_axis
from armlab.planning.motion import current_joints, move_to, set_gripper
from armlab.planning.routes import PASS_OVER_MM, hub_route, obstruction, rise_first
from armlab.planning.scene import LEVEL_TOLERANCE_MM, Scene
from armlab.station.routines import Routine, RoutineError, Say, Until
from armlab.vision.arm_height import height_error
from armlab.vision.blocks import Block

if TYPE_CHECKING:
    from armlab.clock import Clock
    from armlab.hardware.arm import RX200Driver
    from armlab.hardware.camera import Camera
    from armlab.station.arm_control import ArmControl
    from armlab.station.perception import Perception
    from armlab.vision.calibration import Calibration

RETRY_DEPTH_MM = (0.0, 5.0, -4.0)
"""Extra grasp depth on the first, second and third attempt (mm)."""
STANDS_ON_MM = 5.0
"""A block whose bottom is seen this far above the board stands on something."""
FINGER_CLEARANCE_MM = 3.0
"""Gap (mm) kept between the finger pads and what a block being grasped stands on."""
GRASP_PRESSURE = 0.0
"""Gripper effort (0…1) when grasping: the lowest, so the fingers close slowly onto the block."""
GRASP_TOLERANCE_MM = 5.0
"""A grasp is confirmed when the fingers stall within this of the block's edge (mm)."""
OVER_MARGIN_MM = 5.0
"""How much higher (mm) than the least that clears it a route over something in the way goes."""
LIFT_SLACK_MM = 5.0
"""A tip this little (mm) below the travel height is not lifted to it before a look."""
WITHDRAW_ABOVE_MM = 20.0
"""A tip more than this (mm) above the look pose's height first comes back over the mount before a look."""
AT_LOOK_RAD = 0.05
"""An arm whose every joint is this close (rad) to the look pose already stands there."""
RELEASE_ATTEMPTS = 3
"""How many times the gripper is told to open on a release before the camera is asked."""
RELEASE_MARGIN_MM = 8.0
"""A release is done once the fingers are this much wider than the block (mm)."""

FRAME_TIMEOUT = 10.0
"""Longest wait (s) for a camera frame."""
DETECT_TIMEOUT = 120.0
"""Longest wait (s) for a detection (a fast simulated clock on a loaded machine makes them look slow)."""
FLOOR_TIP_Z = 3.0
"""Lowest tip height commanded (mm)."""
STILL_MM = 5.0
"""A block seen again this close to where it was (mm) after a missed grasp has not moved: the arm missed it."""
RELOCATE_MM = 80.0
"""How far from where it was last seen (or from its target) a block is looked for again after a failure (mm)."""
STAGE_ABOVE_MM = 6.0
"""Spread of the expected arm error (mm, at pick and target together) above which a precise placement is
staged."""
NUDGES = 2
"""How many times a precise placement sets a block again to bring it within the precision asked."""
CLEAR_ATTEMPTS = 2
"""How many times a block in the way of a target is tried to be moved aside."""
LEARN_MIN_DOWN = math.cos(math.radians(30.0))
"""Placements are learned from when the gripper axis was within 30° of straight down (its downward component)."""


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
class PlannerParts:
    """The parts of a station the planner works with: the arm and its command thread, the camera, the clock,
    block perception, the workers for slow work, and ``calibration()``, the calibration in force."""

    arm: RX200Driver
    control: ArmControl
    camera: Camera
    clock: Clock
    perception: Perception
    jobs: Executor
    calibration: Callable[[], Calibration | None]

    @classmethod
    def of(cls, station) -> PlannerParts:
        """The parts of ``station`` (its calibration read when asked for, so a new one is used at once)."""
        return cls(station.arm, station.control, station.camera, station.clock, station.perception, station.jobs,
                   lambda: station.calibration)


class Planner:
    """Pick and place with a station's ``parts``, keeping what the camera saw (``scene``), the held block and
    the learned ``correction``."""

    def __init__(self, parts: PlannerParts, settings: Settings | None = None, correction: Correction | None = None):
        self.parts = parts
        self.settings = settings or Settings()
        self.correction = correction or Correction()
        self.scene = Scene()
        self.held: Held | None = None

    # --- seeing -------------------------------------------------------------------------------------------------

    def look(self) -> Routine:
        """Take the arm out of the camera's view, detect on a frame taken after it stopped; returns Detections
        (what was seen, and the blocks hidden since an earlier look)."""
        if np.max(np.abs(current_joints(self.parts) - LOOK)) > AT_LOOK_RAD:
            yield from self._lift()
            yield from self._withdraw()
            yield from move_to(self.parts, LOOK, self.settings.travel_speed)
        return self.scene.update((yield from self.detect_in_place()))

    def detect_in_place(self) -> Routine:
        """Detections on a frame taken from now with the arm where it stands (what it hides is not seen; its own
        pixels are told apart by its joint angles); the scene is not updated."""
        perception = self.parts.perception
        return (yield from self._on_new_frame(lambda frame, _: perception.detect(frame), "block detection"))

    def height_error(self) -> Routine:
        """How much higher (mm) the arm stands than its encoders say, seen on a frame taken after it stopped
        (``vision.arm_height``); None when the camera cannot tell."""
        return (yield from self._on_new_frame(height_error, "measuring the arm's height"))

    def _on_new_frame(self, analyse, what: str) -> Routine:
        """``analyse(frame, calibration)`` of the first camera frame taken from now, off the state machine's
        thread; returns its result and raises what it raised."""
        parts = self.parts
        after = parts.clock.now()

        def on_frame():
            frame = parts.camera.read(FRAME_TIMEOUT)
            while frame.timestamp < after:
                frame = parts.camera.read(FRAME_TIMEOUT)
            return analyse(frame, parts.calibration())

        job = parts.jobs.submit(on_frame)
        yield Until(job.done, DETECT_TIMEOUT, what)
        if job.exception() is not None:
            raise job.exception()
        return job.result()

    # --- paths ----------------------------------------------------------------------------------------------------

    def _travel_z(self) -> float:
        """Tip height (mm) at which the arm clears everything seen, carrying what it holds."""
        return self.scene.clearance_z(self.held.edge if self.held else 0.0)

    def _path(self, x: float, y: float, z: float, yaw: float, face_period: float) -> Path:
        """``approach.path_to`` (x, y, z) mm with the fingers along ``yaw`` rad, from where the arm is, at the
        travel height and the settings' steepest tilt. Raises UnreachableError."""
        return path_to(x, y, z, yaw, current_joints(self.parts), self._travel_z(), face_period,
                       self.settings.min_pitch)

    def _follow(self, path: Path) -> Routine:
        """Go down a path: travel to its first pose (round what stands in the way), fast to the next ones, at
        the approach speed for the last ``slow``."""
        n = len(path.poses)
        for i, q in enumerate(path.poses):
            speed = self.settings.approach_speed if i >= n - path.slow else self.settings.travel_speed
            if i == 0:
                yield from self._turn_toward(q)
            yield from move_to(self.parts, q, speed)

    def _turn_toward(self, q) -> Routine:
        """Before travelling to ``q``: when the way there passes something standing taller than the tip will
        be, rise first, or else go round by the waist axis (``routes``). Raises RouteBlockedError (before
        moving) when both ways are blocked too."""
        current = np.array(current_joints(self.parts), dtype=float)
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
                    yield from move_to(self.parts, pose, self.settings.travel_speed)
                return
        end = fk_pox(goal)[:3, 3]
        raise RouteBlockedError(f"the way to ({end[0]:.0f}, {end[1]:.0f}, {end[2]:.0f}) mm is blocked by "
                                f"something {thing.z:.0f} mm tall at ({thing.x:.0f}, {thing.y:.0f}); nothing moved")

    def _retreat(self, path: Path) -> Routine:
        """Come back up a path (all but its last pose, in reverse)."""
        for i, q in enumerate(reversed(path.poses[:-1])):
            yield from move_to(self.parts, q, self.settings.approach_speed if i == 0 else self.settings.travel_speed)

    def _withdraw(self) -> Routine:
        """From above something taller than the look pose, first come back over the mount at the same height,
        so that the way down to the look pose cannot sweep through a tall tower."""
        q = current_joints(self.parts)
        T = fk_pox(q)
        if T[2, 3] <= LOOK_TIP[2] + WITHDRAW_ABOVE_MM:
            return
        back = solve_ik((LOOK_TIP[0], LOOK_TIP[1], T[2, 3]), math.pi / 2, current=q)
        if back.ok:
            yield from move_to(self.parts, back.best, self.settings.travel_speed)

    def _lift(self) -> Routine:
        """Straight up from where the tip is to the travel height, if it is lower (and that is reachable)."""
        q = current_joints(self.parts)
        T = fk_pox(q)
        z = self._travel_z()
        if T[2, 3] >= z - LIFT_SLACK_MM:
            return
        pitch, roll = approach_angles(T)
        up = solve_ik((T[0, 3], T[1, 3], z), pitch, roll, current=q)
        if up.ok:
            yield from move_to(self.parts, up.best, self.settings.approach_speed)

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
        yaw, period = block.yaw, CUBE_PERIOD if block.kind == "cube" else math.pi
        if finger_yaw is not None:
            yaw, period = finger_yaw, math.pi
        path = self._path(x, y, z, yaw, period)
        arm = self.parts.arm
        if arm.gripper_status != "open":
            yield from set_gripper(self.parts, "open")
        yield from self._follow(Path(path.poses[:-1], slow=0))
        if block.z - height > STANDS_ON_MM:  # the fingers must not reach what it stands on
            lowest = block.z - height + PAD_BEYOND_TIP_MM + FINGER_CLEARANCE_MM
            error = yield from self.height_error()
            if error is None:
                error = -unseen_sag(x, y)
            higher = None if z + error >= lowest else retargeted(path.poses[-1], x, y, lowest - error)
            if higher is not None:
                yield Say(f"the arm stands {-error:.0f} mm low here: grasping higher")
                z, path = lowest - error, Path((*path.poses[:-1], higher))
        yield from move_to(self.parts, path.poses[-1], self.settings.approach_speed)
        yield from set_gripper(self.parts, "closed", GRASP_PRESSURE)
        self.scene.forget(block)
        if not arm.grasp_confirmed(edge - GRASP_TOLERANCE_MM, edge + GRASP_TOLERANCE_MM):
            opening = arm.gripper_opening_mm or 0.0
            fingers = fk_pox(path.poses[-1])[:2, 1]
            yield from set_gripper(self.parts, "open")
            yield from self._retreat(path)
            raise GraspMissed(f"missed the {block.color} {block.size} block at ({block.x:.0f}, {block.y:.0f}) mm: "
                              f"the fingers closed to {opening:.0f} mm, expected {edge:.0f} ± "
                              f"{GRASP_TOLERANCE_MM:.0f} mm", math.atan2(fingers[1], fingers[0]))
        self.held = Held(block.color, block.size, edge, z - (block.z - height), np.array([block.x, block.y]),
                         np.array([x, y, z]), pad_axis(fk_pox(path.poses[-1])), block.kind)
        yield from self._retreat(path)
        return self.held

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
        path = self._path(sx, sy, z, yaw, period)
        yield from self._follow(Path(path.poses[:-1], slow=0))
        if self.parts.arm.gripper_status != "holding":
            self.held = None
            yield from set_gripper(self.parts, "open")
            raise BlockDropped(f"the {held.color} {held.size} block fell out of the gripper on the way to "
                               f"({x:.0f}, {y:.0f}) mm")
        yield from move_to(self.parts, path.poses[-1], self.settings.approach_speed)
        yield from self._release(held)
        self.held = None
        yield from self._retreat(path)
        T = fk_pox(path.poses[-1])
        learn = -T[2, 0] > LEARN_MIN_DOWN and held.kind == "cube"  # an arch slides onto what it goes over
        return Release(np.array([sx, sy, z]), pad_axis(T) if learn else None, held)

    def _release(self, held: Held) -> Routine:
        """Open until the fingers read clear of the block (an opening that stalls is commanded again); if they
        never do, say so and go on: the camera then tells whether the block was let go."""
        arm = self.parts.arm
        for _ in range(RELEASE_ATTEMPTS):
            yield from set_gripper(self.parts, "open")
            if (arm.gripper_opening_mm or 0.0) >= held.edge + RELEASE_MARGIN_MM:
                return
        yield Say(f"the gripper reads {arm.gripper_opening_mm or 0.0:.0f} mm after opening on the "
                  f"{held.color} block ({arm.gripper_status}); checking with the camera")

    def confirm(self, x: float, y: float, support_z: float, release: Release, measured: bool = False
                ) -> Routine:
        """Look, find the block of ``release`` near (x, y) on ``support_z``, learn the arm's error from where it
        landed (``measured``: see ``Correction.learn``); returns the Block. Raises BlockDropped when it is not
        there (fallen, toppled)."""
        color, size, kind = release.held.color, release.held.size, release.held.kind
        yield from self.look()
        block = self.scene.placed(color, size, x, y, support_z, kind)
        if block is None:
            seen = self.scene.find(color, size, near=(x, y), kind=kind)
            where = f"; nearest seen at ({seen.x:.0f}, {seen.y:.0f}, {seen.z:.0f}) mm" if seen else ""
            raise BlockDropped(f"the {color} {size} block is not at ({x:.0f}, {y:.0f}) mm on a {support_z:.0f} mm "
                               f"surface after placing it (it fell or toppled){where}")
        held = release.held
        if release.pad is not None:
            self.correction.learn(Sample(release.sent, np.array([block.x, block.y]), release.pad, held.seen,
                                         held.grasp, held.pad), measured)
        return block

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
        expected = self.scene.surface_at(x, y) if support_z is None else support_z
        below = self.scene.block_at(x, y)
        if below is not None and expected > 0 and abs(below.z - expected) < LEVEL_TOLERANCE_MM:
            x, y = below.x, below.y  # stack on the block as it stands, not on the nominal spot
        held_by = grip(block.kind, block.size)
        height = held_by.height
        check_reachable(x, y, expected + height - held_by.depth + held_by.clearance, current_joints(self.parts),
                        self.settings.min_pitch)
        if precision_mm is None:
            return (yield from self._move(block, x, y, expected, finger_yaw, spare_spots, attempts,
                                          confirm=confirm))
        spread = math.hypot(self.correction.uncertainty_mm(block.x, block.y, block.z),
                            self.correction.uncertainty_mm(x, y, expected + height))
        sx, sy = self.scene.staging(block, x, y, expected) if spread > STAGE_ABOVE_MM else (x, y)
        placed = yield from self._move(block, sx, sy, expected, finger_yaw, spare_spots, attempts, nominal=(x, y))
        for _ in range(NUDGES):
            off = math.hypot(placed.x - x, placed.y - y)
            if off <= precision_mm:
                break
            yield Say(f"the {placed.color} block stands {off:.0f} mm from ({x:.0f}, {y:.0f}): setting it again")
            placed = yield from self._move(placed, x, y, expected, finger_yaw, spare_spots, attempts, finger_yaw)
        return placed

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
                obstacle = next(filter(None, (self.scene.obstacle(*p, expected, block, finger_yaw) for p in spots)),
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
                yield Say(f"{error}; looking again")
                yield from self.look()
                placed = self.scene.placed(block.color, block.size, x, y, expected, block.kind)
                if placed is not None:
                    return placed
                found = (self.scene.find(block.color, block.size, (block.x, block.y), RELOCATE_MM, block.kind)
                         or self.scene.find(block.color, block.size, (x, y), RELOCATE_MM, block.kind))
                if found is None:
                    raise RoutineError(f"{error}; the block is no longer seen") from error
                if self.scene.reserved_at(found.x, found.y):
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

    def _clear(self, occupant: Block, spare_spots) -> Routine:
        """Move ``occupant`` (in the way of a target) to a free spot and look again."""
        yield Say(f"a {occupant.color} block at ({occupant.x:.0f}, {occupant.y:.0f}) is in the way: moving it aside")
        spot = self.scene.free_spot(occupant.size, spare_spots)
        yield from self.transfer(occupant, *spot, support_z=0.0, attempts=CLEAR_ATTEMPTS)
        yield from self.look()
