"""Timed joint moves and gripper actions as step routines (joint angles rad, speeds rad/s, times s).

A move's time comes from its largest joint displacement at a chosen maximum speed (each joint also kept under
a fraction of its own limit), as the lab's teach-and-repeat advice asks, so every move runs at a steady top
speed. Every move (home and sleep, teach-and-repeat, pick and place, routes) passes ``move_to``, which refuses
one that would run the arm into its own base or shoulder, before anything moves.

Every function here takes ``parts``: anything with ``.arm`` (the arm driver: ``state``, ``gripper_status``,
``torque_enabled``, ``status``) and ``.control`` (the arm command thread) — a ``Station`` or the planner's
narrower parts.
"""

from __future__ import annotations

import math

import numpy as np

from armlab.errors import UnreachableError
from armlab.kinematics.geometry import HOME, VELOCITY_LIMIT
from armlab.planning.routes import self_collision_on_way
from armlab.station.routines import CommandDone, Routine, RoutineError, Sleep, Until

MIN_MOVE_S = 0.3
"""Shortest moving time (s) of a move, unless it asks for another."""
LIMIT_MARGIN = 0.95
"""Fraction of each joint's speed limit a move may use, unless it asks for another."""
ARRIVAL_TOLERANCE = 0.03
"""Largest joint error (rad) at which a move counts as arrived."""
ARRIVAL_TIMEOUT = 10.0
"""Longest time (s) past its moving time a move may take to arrive: on a loaded computer the joint states can
come late, and a loaded arm settles slowly, so a shorter wait would fail moves that do arrive."""
GRIPPER_TIMEOUT = 8.0
"""Longest time (s) the gripper may take to open or close."""
GRIPPER_DWELL_S = 0.2
"""Pause (s) after the fingers stop, so a released block has settled before the arm moves on."""
SETTLED = frozenset({"open", "closed", "holding", "blocked", "idle"})
"""Gripper statuses that mean its fingers have stopped."""


def move_time(start, goal, max_speed: float = math.inf, *, speed_fraction: float = LIMIT_MARGIN,
              min_time: float = MIN_MOVE_S) -> float:
    """Moving time (s) of the joint move ``start`` → ``goal`` (rad): its largest joint displacement at
    ``max_speed`` rad/s (default: only the joints' limits bound it), no joint over ``speed_fraction`` of its own
    speed limit, and at least ``min_time`` s."""
    travel = np.abs(np.asarray(goal, float) - np.asarray(start, float))
    speeds = np.minimum(max_speed, VELOCITY_LIMIT * speed_fraction)
    return max(min_time, float(np.max(travel / speeds)))


def current_joints(parts) -> np.ndarray:
    """The arm's measured joint angles (rad), home before the first measurement."""
    state = parts.arm.state
    return HOME.copy() if state is None else np.array(state.positions)


def move_to(parts, q, max_speed: float = math.inf, *, speed_fraction: float = LIMIT_MARGIN,
            min_time: float = MIN_MOVE_S, accel_time: float | None = None) -> Routine:
    """Move to ``q`` (rad) in the ``move_time`` from the measured joints (``max_speed`` rad/s, ``speed_fraction``,
    ``min_time`` s as there), accelerating for ``accel_time`` s (default a quarter of the moving time; at most
    half of it); wait until a measured state has every joint within ARRIVAL_TOLERANCE of ``q``, up to
    ARRIVAL_TIMEOUT s after the moving time, else raise RoutineError. Raises UnreachableError, before moving,
    when the arm would run into itself there or on the way."""
    q = np.asarray(q, float)
    start = current_joints(parts)
    problem = self_collision_on_way(start, q)
    if problem:
        goal = ", ".join(f"{a:.0f}" for a in np.degrees(q))
        raise UnreachableError(f"refused the move to joints ({goal})°: {problem}; nothing moved")
    duration = move_time(start, q, max_speed, speed_fraction=speed_fraction, min_time=min_time)
    accel = duration / 4 if accel_time is None else min(accel_time, duration / 2)
    yield CommandDone(parts.control.move(q, duration, accel))
    yield Sleep(duration * 0.9)
    yield Until(lambda: _arrived(parts, q), duration * 0.1 + ARRIVAL_TIMEOUT, "the move to the target")


def _arrived(parts, q: np.ndarray) -> bool:
    """Whether the arm has reported a state with every joint within ARRIVAL_TOLERANCE of ``q`` (rad)."""
    state = parts.arm.state
    return state is not None and float(np.max(np.abs(state.positions - q))) < ARRIVAL_TOLERANCE


def set_gripper(parts, state: str, pressure: float = 0.5) -> Routine:
    """Open or close the gripper (``state`` 'open' | 'closed') with ``pressure`` 0…1 (PWM effort, so also
    finger speed) and wait until the fingers stop."""
    if state not in ("open", "closed"):
        raise ValueError(f"gripper state must be 'open' or 'closed', got {state!r}")
    control = parts.control
    command = control.gripper_open(pressure) if state == "open" else control.gripper_close(pressure)
    yield CommandDone(command)
    yield Sleep(0.1)
    yield Until(lambda: parts.arm.gripper_status in SETTLED, GRIPPER_TIMEOUT, f"the gripper going {state}")
    yield Sleep(GRIPPER_DWELL_S)


def torque(parts, on: bool) -> Routine:
    """Turn the arm's torque on or off (off: support the arm first; it can then be guided by hand)."""
    arm = parts.arm
    command = parts.control.torque(on)
    yield CommandDone(command)
    if arm.torque_enabled != on:
        raise RoutineError(f"the torque did not turn {'on' if on else 'off'}: {arm.status}")
