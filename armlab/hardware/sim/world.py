"""The simulated workcell's world: the objects on the board (``objects``), the board's layout and tags, and their
simple physics (world frame, mm, rad).

World frame as in docs/architecture.md: origin on the board surface at the waist axis, +x right, +y forward, +z up.
The board is a ``BoardLayout`` (``armlab.board``; the lab's by default), the tags its own unless given.

**Time.** ``World.script`` moves scenery by a function of world time (a hand reaching in and withdrawing) and
``World.add_at`` puts an object into the world at a given time; both happen at the first ``step`` from then on.

**Physics** (``World.step``, fed with the servos' encoder angles) is just enough for pick and place:

- The tip pose is FK of the *true* joints (``arm_model.ArmImperfections``). The fingers close along the tip's
  y axis.
- When the tip is at least ``grasp.GRIP_DEPTH_MM`` below an object's top, the line through it along the finger
  axis crosses the object and the object fits between the open fingers (the pads clear of it), the object is
  between the fingers: the gripper servo gets a stall limit at the object's width across the finger
  axis (``set_stall_limit(angle_from_opening(width))``), closing fingers centre it, and once the opening is
  down to the width it is grasped. It and whatever rests on it then move with the tip (upright, turning with
  the finger axis); pressed onto a support it slips up between the fingers rather than sinking in.
- What rests on the held object (a pile) stays on it only while it is stable (``pile``): the tip's acceleration,
  measured from its positions over simulated time, or the tilt the gripper has given the pile since the grasp
  can tip the part above a level over the edge of what is below; what tips falls and lies scattered beyond
  the pivot. A pile set down with its centre of mass outside its contacts on what is below falls the same way.
  The camera sees a held pile lean with the tip's tilt (its faces drawn level).
- Opening past the width releases it (stall limit None, set again while the tip stays between its faces): it
  drops onto the board, keeping x, y and yaw, or onto the highest top below its footprint, where it comes to
  rest a little off (a few mm and under 2°, drawn from the world's ``seed``). If its centre of mass is
  outside the hull of its contact areas it topples over that edge and lies on its side beside the support.
  A semicircle's round top only carries along its ridge; an arch passes over what fits in its cut-out, and an
  arch let down over a semicircle it is nearly aligned with slides down the curve onto it, centred
  (``support.SEAT_MM``, ``support.SEAT_YAW``).
- A finger or the palm entering an object it is not holding is a collision (one event per contact): the object,
  with what rests on it, is pushed horizontally the shortest way out; anything left unsupported falls.

Simplified away: the arm's links other than the gripper touch nothing; a carried object passes sideways through
others; footprints are convex (a triangle's, a cylinder's as a 24-gon; an arch's is its box) and heights are
bounding heights; objects do not slide, bounce or roll once at rest.
"""

from __future__ import annotations

import bisect
import math
import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from armlab.board import DEFAULT_BOARD, BoardLayout, TagSpec
from armlab.hardware.sim.arm_model import ArmImperfections
from armlab.hardware.sim.grasp import (
    CONTACT_MARGIN_MM,
    FINGER_SAMPLES_MM,
    GRASP_SLACK_MM,
    RELEASE_SLACK_MM,
    Grip,
    between_faces,
    centring_shift,
    finger_points,
    offset_along,
    pads_clear,
    width_across,
)
from armlab.hardware.sim.objects import SCENERY_KINDS, SimObject, overlap_area, top_face
from armlab.hardware.sim.pile import GRAVITY_MM_S2, PileFailure, TipMotion, pile_failure, stacking_offset
from armlab.hardware.sim.polygons import inside_depth, polygon_centroid
from armlab.hardware.sim.support import fits_under_arch, seated, stable
from armlab.kinematics.fk import fk_pox
from armlab.kinematics.geometry import RX200, ArmGeometry
from armlab.kinematics.gripper import angle_from_opening, opening_from_angle
from armlab.kinematics.transforms import wrap_angle

SETTLE_MM = 0.5
"""An object whose bottom is this far above its support falls."""


@dataclass(frozen=True)
class WorldEvent:
    """Something that happened in the world at virtual time ``time`` (s).

    ``kind`` is ``grasp``, ``release``, ``drop`` (an object fell onto a support), ``topple`` or ``collision``.
    """

    time: float
    kind: str
    object_id: int
    detail: str = ""


class World:
    """The workcell's objects on ``board`` (its tags unless ``tags`` are given) and their physics; thread-safe.

    ``gripper_servo`` (anything with ``set_stall_limit(angle_rad | None)``, normally ``chain.servo(7)``) is told
    where an object between the fingers stops the gripper closing; ``seed`` draws how blocks set on others come
    to rest.
    """

    def __init__(
        self,
        objects=(),
        tags=None,
        board: BoardLayout = DEFAULT_BOARD,
        imperfections: ArmImperfections | None = None,
        geometry: ArmGeometry = RX200,
        gripper_servo=None,
        max_events: int = 1000,
        seed: int = 0,
    ):
        self._lock = threading.RLock()
        self._objects: dict[int, SimObject] = {}
        self._version = 0
        self._tags = board.tags if tags is None else tuple(tags)
        self._board = board
        self.imperfections = imperfections if imperfections is not None else ArmImperfections.realistic()
        self.geometry = geometry
        self.gripper_servo = gripper_servo
        self._events: deque[WorldEvent] = deque(maxlen=max_events)
        self._grip: Grip | None = None
        self._held: int | None = None
        self._candidate: int | None = None
        self._stall: float | None = None
        self._contacts: set[int] = set()
        self._play = np.zeros(5)
        self._last_q: np.ndarray | None = None
        self._last_inputs: tuple | None = None
        self._scripts: dict[int, Callable[[float], SimObject | None]] = {}
        self._arrivals: list[tuple[float, int, SimObject]] = []
        self._rng = np.random.default_rng(seed)
        self._tip_motion = TipMotion()
        self._tip: np.ndarray | None = None
        for obj in objects:
            self.add(obj)

    # --- snapshots ---------------------------------------------------------------------------------------------

    @property
    def objects(self) -> tuple[SimObject, ...]:
        """Every object as it is seen: a held pile leaning with the tip's tilt (``Grip.seen``)."""
        with self._lock:
            shown = dict(self._objects)
            if self._holding_pile() and self._tip is not None:
                shown.update(self._grip.seen(self._objects, self._tip))
            return tuple(shown.values())

    @property
    def version(self) -> int:
        """Increases whenever any object is added, removed or moves."""
        with self._lock:
            return self._version

    @property
    def tags(self) -> tuple[TagSpec, ...]:
        return self._tags

    @property
    def board(self) -> BoardLayout:
        return self._board

    @property
    def held_id(self) -> int | None:
        with self._lock:
            return self._held

    @property
    def events(self) -> tuple[WorldEvent, ...]:
        with self._lock:
            return tuple(self._events)

    def get(self, object_id: int) -> SimObject:
        with self._lock:
            return self._objects[object_id]

    # --- editing (tests, scene generators) ---------------------------------------------------------------------

    def add(self, obj: SimObject) -> SimObject:
        """Put ``obj`` into the world as it is (no settling)."""
        with self._lock:
            if obj.id in self._objects:
                raise ValueError(f"object id {obj.id} is already in the world; pick another id")
            self._objects[obj.id] = obj
            self._version += 1
            return obj

    def remove(self, object_id: int) -> None:
        with self._lock:
            del self._objects[object_id]
            if self._held == object_id:
                self._let_go()
            elif self._grip is not None:
                self._grip.offsets.pop(object_id, None)
            self._version += 1

    def move(self, object_id: int, **changes) -> SimObject:
        """Replace fields of an object (``x``, ``y``, ``z``, ``yaw``, ``tilt``, …) without physics."""
        with self._lock:
            obj = replace(self._objects[object_id], **changes)
            self._objects[object_id] = obj
            self._version += 1
            return obj

    def script(self, object_id: int, pose_at: Callable[[float], SimObject | None]) -> None:
        """From the next ``step`` on, scenery ``object_id`` is ``pose_at(now)`` (world time s): the object it
        returns (a cable or hand of that id), or nothing when it returns None. Replaces an earlier script of that
        id."""
        with self._lock:
            self._scripts[object_id] = pose_at

    def add_at(self, obj: SimObject, time: float) -> None:
        """Put ``obj`` into the world as it is at the first ``step`` at or after world time ``time`` (s)."""
        with self._lock:
            bisect.insort(self._arrivals, (float(time), obj.id, obj), key=lambda a: a[:2])

    def _run_timeline(self, now: float) -> None:
        """Add the objects due by ``now`` and pose the scripted scenery."""
        while self._arrivals and self._arrivals[0][0] <= now:
            self.add(self._arrivals.pop(0)[2])
        for object_id, pose_at in self._scripts.items():
            obj = pose_at(now)
            if obj is None:
                if self._objects.pop(object_id, None) is not None:
                    self._version += 1
            elif self._objects.get(object_id) != obj:
                if obj.id != object_id or not obj.scenery:
                    raise ValueError(f"the script of object {object_id} gave {obj.kind} {obj.id}; scripts move "
                                     f"scenery ({', '.join(SCENERY_KINDS)}) of their own id only")
                self._objects[object_id] = obj
                self._version += 1

    def _bodies(self) -> list[SimObject]:
        """The objects physics acts on: all but scenery."""
        return [o for o in self._objects.values() if not o.scenery]

    # --- the arm as the world sees it ----------------------------------------------------------------------------

    def payload(self) -> float:
        """Mass (g) in the gripper: the held object and everything riding on it."""
        with self._lock:
            if self._grip is None:
                return 0.0
            return sum(self._objects[i].mass() for i in self._grip.offsets)

    def true_joints(self, q_encoder, load: float | None = None) -> np.ndarray:
        """True joint angles (rad) for encoder angles ``q_encoder``: offsets, backlash play, gravity sag.

        ``load`` is the payload (g); None means what the gripper holds now. The backlash play is the state that
        ``step`` tracks.
        """
        with self._lock:
            play = self._play.copy()
        payload = self.payload() if load is None else load
        return self.imperfections.true_joints(q_encoder, play, payload, self.geometry)

    def tip_pose(self, q_encoder, load: float | None = None) -> np.ndarray:
        """The true ``T_world_tip`` (4×4, mm) for encoder angles ``q_encoder`` (rad)."""
        return fk_pox(self.true_joints(q_encoder, load), self.geometry)

    def _track_backlash(self, q: np.ndarray) -> None:
        """Backlash as play: the output stays put until the motor has taken up the dead band."""
        if self._last_q is not None:
            self._play = self.imperfections.play_after(self._play, q - self._last_q)
        self._last_q = q.copy()

    # --- physics -------------------------------------------------------------------------------------------------

    def step(self, q_encoder, gripper_angle: float, now: float) -> None:
        """Advance the physics to virtual time ``now`` (s) for the servos' present joint angles (rad) and the
        gripper servo angle (rad). Nothing moves by itself but scripted scenery and scheduled arrivals (run
        first), so a step with the same inputs as the last one (and no edits since) does nothing, unless a pile
        is held (the tip's motion then still counts)."""
        q = np.asarray(q_encoder, dtype=float)
        opening = opening_from_angle(gripper_angle)
        with self._lock:
            self._run_timeline(now)
            inputs = (q.tobytes(), float(gripper_angle), self._version)
            if inputs == self._last_inputs and not self._holding_pile():
                return
            self._track_backlash(q)
            T = self.tip_pose(q)
            self._tip = T
            self._tip_motion.add(now, T[:3, 3])
            before = dict(self._objects)
            if self._grip is not None:
                if opening > self._grip.width + RELEASE_SLACK_MM:
                    self._release(now)
                else:
                    self._carry(T, now)
            if self._grip is None:
                self._approach(T, opening, now)
            self._collide(T, opening, now)
            if self._objects != before:
                self._version += 1
            self._last_inputs = (q.tobytes(), float(gripper_angle), self._version)

    def _log(self, now: float, kind: str, object_id: int, detail: str = "") -> None:
        self._events.append(WorldEvent(now, kind, object_id, detail))

    def _set_stall(self, angle: float | None) -> None:
        if angle != self._stall:
            self._stall = angle
            if self.gripper_servo is not None:
                self.gripper_servo.set_stall_limit(angle)

    def _holding_pile(self) -> bool:
        return self._grip is not None and len(self._grip.offsets) > 1

    def _let_go(self) -> None:
        self._grip, self._held = None, None
        self._set_stall(None)

    # grasping

    def _approach(self, T: np.ndarray, opening: float, now: float) -> None:
        """Find what lies between the open fingers, stall the gripper on it, centre it and grasp it. A tip sent
        lower than the fingertips allow is where they rest on the board (the arm cannot push them further)."""
        T = T.copy()
        T[2, 3] = max(T[2, 3], -min(FINGER_SAMPLES_MM))
        tip, f = T[:3, 3], T[:3, 1]
        candidate = self._objects.get(self._candidate) if self._candidate is not None else None
        if candidate is None or not (between_faces(candidate, tip, f)
                                     and offset_along(candidate, tip, f) <= opening / 2.0):
            fitting = [obj for obj in self._bodies()
                       if between_faces(obj, tip, f) and pads_clear(obj, tip, f, opening)]
            candidate = min(fitting, key=lambda obj: offset_along(obj, tip, f), default=None)
        self._candidate = candidate.id if candidate else None
        if candidate is None:
            self._set_stall(None)
            return
        width = width_across(candidate, f)
        self._set_stall(angle_from_opening(width))
        candidate = self._centre(candidate, tip, f, opening)
        if opening <= width + GRASP_SLACK_MM:
            self._grasp(self._centre(candidate, tip, f, width), T, width, now)

    def _centre(self, obj: SimObject, tip: np.ndarray, f: np.ndarray, opening: float) -> SimObject:
        """Let the closing fingers push ``obj`` along the finger axis until it fits between them."""
        shift = centring_shift(obj, tip, f, opening)
        return obj if shift is None else self._shift_column(obj, shift)

    def _grasp(self, obj: SimObject, T: np.ndarray, width: float, now: float) -> None:
        self._grip, self._held, self._candidate = Grip(width, [obj, *self._riders(obj)], T), obj.id, None
        self._tip_motion.restart()
        self._log(now, "grasp", obj.id, f"width {width:.1f} mm")

    def _riders(self, base: SimObject) -> list[SimObject]:
        """Everything resting on ``base``, directly or through other objects."""
        riders, frontier = [], [base]
        while frontier:
            below = frontier.pop()
            for obj in self._bodies():
                if (
                    obj.id != base.id
                    and obj not in riders
                    and abs(obj.bottom - below.top) < 1.0
                    and overlap_area(obj, below) > 1.0
                ):
                    riders.append(obj)
                    frontier.append(obj)
        return riders

    def _carry(self, T: np.ndarray, now: float) -> None:
        """Move the held object and its riders with the tip; a held object cannot sink into its support (it
        slips up between the fingers instead); a pile that does not stay on it falls."""
        ceiling = self._objects[self._held].bottom + SETTLE_MM + 1.0
        moved = self._grip.carried(self._objects, T)
        held = moved[self._held]
        sink = self._supporters(held, set(moved), ceiling)[0] - held.bottom
        if sink > 0.0:
            self._grip.slip_up(moved, sink)
        self._objects.update(moved)
        if self._holding_pile():
            down = self._grip.pile_frame(T) @ (np.array([0.0, 0.0, -GRAVITY_MM_S2]) - self._tip_motion.acceleration())
            failure = pile_failure(self._held_objects(), [], down)
            if failure is not None:
                for oid in failure.ids:
                    self._grip.offsets.pop(oid)
                self._tip_motion.restart()
                self._scatter(failure, set(self._grip.offsets), now)

    def _held_objects(self) -> list[SimObject]:
        """What the gripper holds, lowest first."""
        return sorted((self._objects[i] for i in self._grip.offsets), key=lambda o: o.bottom)

    def _release(self, now: float) -> None:
        held = self._objects[self._held]
        riders = [i for i in self._grip.offsets if i != held.id]
        self._log(now, "release", held.id)
        self._let_go()
        if riders:
            self._set_down_pile(held, riders, now)
        else:
            self._drop(held, now, stacking=True)
        self._settle(now)

    def _set_down_pile(self, held: SimObject, riders: list[int], now: float) -> None:
        """Let the released ``held`` fall with ``riders`` on it onto what is below; the part of the pile whose
        centre of mass is not over its contacts falls over."""
        ids = {held.id, *riders}
        level, supporters = self._supporters(held, ids)
        fall = held.bottom - level
        dx, dy = stacking_offset(self._rng)[:2] if supporters else (0.0, 0.0)
        for oid in ids:
            obj = self._objects[oid]
            self._objects[oid] = replace(obj, x=obj.x + dx, y=obj.y + dy, z=obj.z - fall)
        if fall > 1.0:
            self._log(now, "drop", held.id, f"fell {fall:.1f} mm with {len(riders)} on it")
        pile = sorted((self._objects[i] for i in ids), key=lambda o: o.bottom)
        failure = pile_failure(pile, supporters, np.array([0.0, 0.0, -1.0]))
        if failure is not None:
            self._scatter(failure, set(), now)

    def _scatter(self, failure: PileFailure, held: set[int], now: float) -> None:
        """Lay the objects of a failed pile on their sides beyond its pivot, each as far out as it stood above
        the level it tipped from; ``held`` stays in the gripper."""
        falling = sorted((self._objects[i] for i in failure.ids), key=lambda o: o.bottom)
        yaw = math.atan2(failure.direction[0], -failure.direction[1])
        for k, obj in enumerate(falling):
            rise = max((obj.bottom + obj.top) / 2.0 - failure.level, obj.dims[1] / 2.0)
            origin = failure.pivot + failure.direction * rise
            lying = replace(obj, x=float(origin[0]), y=float(origin[1]), z=1e4, yaw=yaw, tilt=math.pi / 2)
            self._lay_down(lying, held | {o.id for o in falling[k + 1:]}, now)

    # support, dropping, toppling

    def _supporters(
        self, obj: SimObject, exclude: set[int], ceiling: float | None = None
    ) -> tuple[float, list[SimObject]]:
        """The height (mm) ``obj`` would rest at and the objects it would rest on (empty: the board).

        Only objects whose top is below ``ceiling`` (default: just above the bottom of ``obj``) count.
        """
        ceiling = obj.bottom + SETTLE_MM + 1.0 if ceiling is None else ceiling
        below = []
        for other in self._bodies():
            if other.id == obj.id or other.id in exclude or other.top > ceiling:
                continue
            if obj.kind == "arch" and obj.upright and (fits_under_arch(obj, other) or seated(obj, other)):
                continue
            if overlap_area(obj, other) > 1.0:
                below.append(other)
        if not below:
            return 0.0, []
        level = max(o.top for o in below)
        return level, [o for o in below if o.top > level - 1.0]

    def _support_height(self, obj: SimObject, exclude: set[int]) -> float:
        return self._supporters(obj, exclude)[0]

    def _drop(self, obj: SimObject, now: float, exclude: set[int] = frozenset(), stacking: bool = False
              ) -> SimObject:
        """Let ``obj`` fall onto what is below it (an arch over a semicircle seating on it), then topple it if its
        centre of mass is not supported. ``stacking``: it was set down, and comes to rest on an object a little
        off (``pile.stacking_offset``)."""
        seat = next((s for o in self._bodies() if o.id not in exclude and (s := seated(obj, o))), None)
        if seat is not None:
            off = math.hypot(seat.x - obj.x, seat.y - obj.y)
            obj = seat
            self._log(now, "seat", obj.id, f"centred at ({obj.x:.0f}, {obj.y:.0f}) mm from {off:.1f} mm off")
        level, supporters = self._supporters(obj, exclude | {obj.id})
        fall = obj.bottom - level
        landed = replace(obj, z=obj.z - fall)
        if stacking and supporters and landed.upright:
            dx, dy, dyaw = stacking_offset(self._rng)
            landed = replace(landed, x=landed.x + dx, y=landed.y + dy, yaw=wrap_angle(landed.yaw + dyaw))
        self._objects[obj.id] = landed
        if fall > 1.0:
            self._log(now, "drop", obj.id, f"fell {fall:.1f} mm")
        if supporters and not stable(landed, supporters):
            landed = self._topple(landed, supporters, now, exclude)
        return landed

    def _topple(self, obj: SimObject, supporters: list[SimObject], now: float, exclude: set[int]) -> SimObject:
        """Tip ``obj`` over the edge of its support: it ends lying on its side beside the support."""
        support_centre = np.mean([polygon_centroid(top_face(s)) for s in supporters], axis=0)
        com = polygon_centroid(obj.footprint)
        d = com - support_centre
        d = d / np.linalg.norm(d) if np.linalg.norm(d) > 1e-6 else np.array([1.0, 0.0])
        yaw = math.atan2(d[0], -d[1])
        lying = replace(obj, yaw=yaw, tilt=math.pi / 2)
        for step in range(200):
            origin = com + d * 2.0 * step
            lying = replace(lying, x=float(origin[0]), y=float(origin[1]), z=1e4)
            if all(overlap_area(lying, s) < 1.0 for s in supporters):
                break
        return self._lay_down(lying, exclude, now)

    def _lay_down(self, lying: SimObject, exclude: set[int], now: float) -> SimObject:
        """Let ``lying`` (on its side, high above its spot) down onto what is below it but ``exclude``."""
        level = self._support_height(lying, exclude | {lying.id})
        lying = replace(lying, z=level + lying.dims[1] / 2.0)
        self._objects[lying.id] = lying
        self._log(now, "topple", lying.id, f"landed at ({lying.x:.0f}, {lying.y:.0f}) mm")
        return lying

    def _settle(self, now: float) -> None:
        """Drop every object (lowest first) that has lost its support; what the gripper holds stays up."""
        carried = set(self._grip.offsets) if self._grip else set()
        for oid in [o.id for o in sorted(self._bodies(), key=lambda o: o.bottom)]:
            obj = self._objects[oid]
            if oid in carried:
                continue
            if obj.bottom - self._support_height(obj, carried) > SETTLE_MM:
                self._drop(obj, now, carried)

    # collisions

    def _collide(self, T: np.ndarray, opening: float, now: float) -> None:
        """Push aside every object a finger or the palm has entered (not the held one, nor the one between the
        fingers), logging one collision per contact."""
        points = finger_points(T, opening)
        skip = set(self._grip.offsets) if self._grip else set()
        if self._candidate is not None:
            skip.add(self._candidate)
        pushed = False
        touching = set()
        for oid in [o.id for o in self._bodies()]:
            obj = self._objects[oid]
            if oid in skip or np.min(np.hypot(points[:, 0] - obj.x, points[:, 1] - obj.y)) > obj.radius + 5.0:
                continue
            level = points[(points[:, 2] > obj.bottom) & (points[:, 2] < obj.top)]
            deepest = inside_depth(obj.footprint, level).max(initial=-np.inf)
            if oid in self._contacts and deepest > -3.0:
                touching.add(oid)
            if deepest <= CONTACT_MARGIN_MM:
                continue
            if oid not in self._contacts:
                self._log(now, "collision", oid, f"at z {level[:, 2].min():.0f} mm")
            touching.add(oid)
            if not obj.fixed:
                self._push_out(obj, level)
                pushed = True
        self._contacts = touching
        if pushed:
            self._settle(now)

    def _push_out(self, obj: SimObject, points: np.ndarray) -> None:
        """Shift ``obj`` (and what rides on it) the shortest way out past one of its edges so that none of
        ``points`` is inside it."""
        poly = obj.footprint
        edges = np.roll(poly, -1, axis=0) - poly
        normals = np.column_stack([edges[:, 1], -edges[:, 0]]) / np.linalg.norm(edges, axis=1)[:, None]
        best = None
        for a, n in zip(poly, normals, strict=True):
            shift = 0.0
            for _ in range(len(points) + 1):
                inside = points[inside_depth(poly - n * shift, points) > -CONTACT_MARGIN_MM]
                if len(inside) == 0:
                    break
                shift = max(shift, float(np.max(2.0 * CONTACT_MARGIN_MM - (inside[:, :2] - a) @ n)))
            if best is None or shift < best[0]:
                best = (shift, n)
        self._shift_column(obj, -best[1] * best[0])

    def _shift_column(self, obj: SimObject, delta: np.ndarray) -> SimObject:
        """Move ``obj`` and everything resting on it by ``delta`` (2-vector, mm); returns the moved ``obj``."""
        for member in [obj, *self._riders(obj)]:
            self._objects[member.id] = replace(member, x=member.x + float(delta[0]), y=member.y + float(delta[1]))
        return self._objects[obj.id]

