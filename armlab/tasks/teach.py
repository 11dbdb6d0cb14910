"""Teach and repeat: guide the arm by hand with the torque off, record joint waypoints with the gripper state,
save and load them, and replay them N times (joint angles rad, times s).

Files are JSON ``{"format": "armlab-waypoints", "version": 1, "waypoints": [{"joints": [5 rad],
"gripper": "open" | "closed"}, …]}``, written atomically. A file is read only up to ``MAX_FILE_BYTES``; each
waypoint must have exactly those two keys, its joints five numbers within the joint limits. A file that fails
to parse or validate raises BadFileError and nothing is loaded from it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from armlab.errors import BadFileError, HardwareError
from armlab.file_reading import MB, read_json
from armlab.files import write_json_atomic
from armlab.json_values import array, choice, joint_angles, mapping
from armlab.planning.motion import current_joints, move_to, set_gripper, torque
from armlab.station.routines import Routine, Say, Sleep

FORMAT, VERSION = "armlab-waypoints", 1
GRIPPER_STATES = ("open", "closed")
WAYPOINT_KEYS = ("joints", "gripper")
MAX_FILE_BYTES = MB
"""Largest waypoint file read: some 8000 waypoints of about 120 bytes, loaded in a fraction of a second."""


@dataclass(frozen=True)
class Waypoint:
    """Five joint angles (rad, waist … wrist_rotate) and the gripper state to have there."""

    joints: tuple[float, ...]
    gripper: str = "open"

    def __post_init__(self):
        joints = tuple(float(a) for a in self.joints)
        if len(joints) != 5 or not all(math.isfinite(a) for a in joints):
            raise ValueError(f"a waypoint needs 5 finite joint angles, got {self.joints}")
        if self.gripper not in GRIPPER_STATES:
            raise ValueError(f"gripper must be 'open' or 'closed', got {self.gripper!r}")
        object.__setattr__(self, "joints", joints)


class Teacher:
    """The waypoints being taught; ``gripper`` is the state the next recorded waypoint gets (the GUI's
    open/close buttons set it)."""

    def __init__(self):
        self.waypoints: list[Waypoint] = []
        self.gripper = "open"

    def record(self, station) -> Waypoint:
        """Append the arm's present joint angles with the current gripper state."""
        if station.arm.state is None:
            raise HardwareError("no joint state from the arm yet; check it is connected")
        waypoint = Waypoint(tuple(current_joints(station)), self.gripper)
        self.waypoints.append(waypoint)
        return waypoint

    def clear(self) -> None:
        self.waypoints.clear()

    def save(self, path) -> None:
        """Write the waypoints to ``path`` atomically."""
        write_json_atomic(path, {"format": FORMAT, "version": VERSION,
                                 "waypoints": [{"joints": list(w.joints), "gripper": w.gripper}
                                               for w in self.waypoints]})

    def load(self, path) -> None:
        """Replace the waypoints with those in ``path``; BadFileError (and nothing changed) if it is bad."""
        self.waypoints = load_waypoints(path)


def load_waypoints(path) -> list[Waypoint]:
    """Waypoints from a file of at most ``MAX_FILE_BYTES``; raises BadFileError naming the file and the problem."""
    path = Path(path)
    try:
        document = read_json(path, MAX_FILE_BYTES, "waypoint file")
    except (OSError, ValueError) as error:
        raise BadFileError(f"{path}: cannot read the waypoints ({error})") from error
    if not isinstance(document, dict) or document.get("format") != FORMAT:
        raise BadFileError(f"{path}: not a waypoint file (expected \"format\": \"{FORMAT}\")")
    if document.get("version") != VERSION:
        raise BadFileError(f"{path}: waypoint file version {document.get('version')!r}, this station reads {VERSION}")
    try:
        return [_waypoint(entry, i + 1) for i, entry in enumerate(array(document.get("waypoints"), "waypoints"))]
    except ValueError as error:
        raise BadFileError(f"{path}: {error}; nothing was loaded from it") from None


def _waypoint(entry, number: int) -> Waypoint:
    """Waypoint ``number`` (from 1) of a file: exactly the keys "joints" (five angles in rad within the joint
    limits) and "gripper" ("open" or "closed")."""
    what = f"waypoint {number}"
    keys = set(mapping(entry, what))
    if keys != set(WAYPOINT_KEYS):
        wrong = ", ".join(sorted(keys ^ set(WAYPOINT_KEYS)))
        raise ValueError(f"{what} must have exactly the keys {', '.join(WAYPOINT_KEYS)} (not so: {wrong})")
    return Waypoint(joint_angles(entry["joints"], f"{what} joints"),
                    choice(entry["gripper"], GRIPPER_STATES, f"{what} gripper"))


def start_teaching(station) -> Routine:
    """Torque off so the arm can be guided by hand (support it first)."""
    yield from torque(station, False)
    return "Torque off: guide the arm and record waypoints"


def repeat(station, waypoints, cycles: int, moving_time_s: float, accel_time_s: float | None = None) -> Routine:
    """Replay ``waypoints`` ``cycles`` times, each move to the next waypoint taking ``moving_time_s`` s (longer
    where that would drive a joint past its share of its speed limit) and accelerating for ``accel_time_s`` s
    (default a quarter of the moving time); the next step waits until the whole
    moving time has passed, as the lab's replay does, so the gripper acts once the arm has run its move. The
    gripper is switched only where the recorded state changes."""
    waypoints = list(waypoints)
    if not waypoints:
        return "Nothing to repeat: record some waypoints first"
    if not station.arm.torque_enabled:
        yield from torque(station, True)
    gripper = None
    for cycle in range(cycles):
        for i, waypoint in enumerate(waypoints):
            yield Say(f"Repeat: cycle {cycle + 1}/{cycles}, waypoint {i + 1}/{len(waypoints)}")
            started = station.clock.now()
            yield from move_to(station, waypoint.joints, min_time=moving_time_s, accel_time=accel_time_s)
            yield Sleep(max(0.0, started + moving_time_s - station.clock.now()))
            if waypoint.gripper != gripper:
                yield from set_gripper(station, waypoint.gripper)
                gripper = waypoint.gripper
    return f"Repeated {len(waypoints)} waypoints {cycles} time(s)"
