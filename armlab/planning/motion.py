"""Timed joint moves and gripper actions as step routines (joint angles rad, speeds rad/s, times s).

A move's time comes from its largest joint displacement at a chosen maximum speed (each joint also kept under
its own limit), as the lab's teach-and-repeat advice asks, so every move runs at a steady top speed. Every
planned move (teach-and-repeat, pick and place, routes) passes ``move_to``, which refuses one that would run the
arm into its own base or shoulder, before anything moves.
"""

from __future__ import annotations

import numpy as np

from armlab.errors import UnreachableError
from armlab.kinematics.geometry import HOME, VELOCITY_LIMIT
from armlab.planning.routes import self_collision_on_way
from armlab.station.routines import ARRIVAL_TOLERANCE, CommandDone, Routine, RoutineError, Sleep, Until

MIN_MOVE_S = 0.3
"""Shortest moving time (s) given to any move."""
LIMIT_MARGIN = 0.95
"""Fraction of each joint's speed limit a move may use."""
ARRIVAL_TIMEOUT = 10.0
"""Longest time (s) past its moving time a move may take to arrive (joint states can come late)."""
GRIPPER_TIMEOUT = 8.0
"""Longest time (s) the gripper may take to open or close."""
GRIPPER_DWELL_S = 0.2
"""Pause (s) after the fingers stop, so a released block has settled before the arm moves on."""
SETTLED = frozenset({"open", "closed", "holding", "blocked", "idle"})
"""Gripper statuses that mean its fingers have stopped."""


def move_time(start, goal, max_speed: float) -> float:
    """Moving time (s) taking the largest joint displacement at ``max_speed`` rad/s (no joint over its limit)."""
    travel = np.abs(np.asarray(goal, float) - np.asarray(start, float))
    speeds = np.minimum(max_speed, VELOCITY_LIMIT * LIMIT_MARGIN)
    return max(MIN_MOVE_S, float(np.max(travel / speeds)))


def current_joints(station) -> np.ndarray:
    """The arm's measured joint angles (rad), home before the first measurement."""
    state = station.arm.state
    return HOME.copy() if state is None else np.array(state.positions)


def move_to(station, q, max_speed: float) -> Routine:
    """Move to ``q`` (rad) with the time from the largest displacement at ``max_speed`` rad/s; wait until
    every joint is within ARRIVAL_TOLERANCE of it (up to ``ARRIVAL_TIMEOUT`` s after the moving time).
    Raises UnreachableError, before moving, when the arm would run into itself there or on the way."""
    q = np.asarray(q, float)
    start = current_joints(station)
    problem = self_collision_on_way(start, q)
    if problem:
        goal = ", ".join(f"{a:.0f}" for a in np.degrees(q))
        raise UnreachableError(f"refused the move to joints ({goal})°: {problem}; nothing moved")
    duration = move_time(start, q, max_speed)
    yield CommandDone(station.control.move(q, duration, duration / 4))
    yield Sleep(duration * 0.9)
    yield Until(lambda: float(np.max(np.abs(current_joints(station) - q))) < ARRIVAL_TOLERANCE,
                duration * 0.1 + ARRIVAL_TIMEOUT, "the move to the target")


def set_gripper(station, state: str, pressure: float = 0.5) -> Routine:
    """Open or close the gripper (``state`` 'open' | 'closed') with ``pressure`` 0…1 (PWM effort, so also
    finger speed) and wait until the fingers stop."""
    if state not in ("open", "closed"):
        raise ValueError(f"gripper state must be 'open' or 'closed', got {state!r}")
    control = station.control
    command = control.gripper_open(pressure) if state == "open" else control.gripper_close(pressure)
    yield CommandDone(command)
    yield Sleep(0.1)
    yield Until(lambda: station.arm.gripper_status in SETTLED, GRIPPER_TIMEOUT, f"the gripper going {state}")
    yield Sleep(GRIPPER_DWELL_S)


def torque(station, on: bool) -> Routine:
    """Turn the arm's torque on or off (off: support the arm first; it can then be guided by hand)."""
    arm = station.arm
    command = station.control.torque(on)
    yield CommandDone(command)
    if arm.torque_enabled != on:
        raise RoutineError(f"the torque did not turn {'on' if on else 'off'}: {arm.status}")
