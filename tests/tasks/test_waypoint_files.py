"""Waypoint files are checked value by value: every waypoint has exactly its keys, five numbers (not strings,
booleans or objects) within the joint limits and a gripper state; a bad or oversized file loads nothing."""

import json
import subprocess

import pytest

from armlab.errors import BadFileError
from armlab.tasks.teach import Teacher, Waypoint

KEPT = [Waypoint((0.1, 0.2, 0.3, 0.4, 0.5), "closed")]
GOOD = {"joints": [0.0, 0.1, -0.2, 0.3, 0.0], "gripper": "open"}


def document(*waypoints) -> str:
    return json.dumps({"format": "armlab-waypoints", "version": 1, "waypoints": list(waypoints)})


BAD = {
    "angle as a string": (document(GOOD, {"joints": ["0.1", 0, 0, 0, 0], "gripper": "open"}),
                          'waypoint 2 joints[0] must be a finite number, not "0.1"'),
    "angle as a boolean": (document({"joints": [0, True, 0, 0, 0], "gripper": "open"}),
                           "waypoint 1 joints[1] must be a finite number, not true"),
    "joints as an object": (document({"joints": {"0.1": 1, "0.2": 2, "0.3": 3, "0.4": 4, "0.5": 5},
                                      "gripper": "open"}), "waypoint 1 joints must be a list"),
    "joints as a string": (document({"joints": "00000", "gripper": "open"}), "waypoint 1 joints must be a list"),
    "nested angle": (document({"joints": [[0], 0, 0, 0, 0], "gripper": "open"}), "joints[0] must be a finite"),
    "six angles": (document({"joints": [0] * 6, "gripper": "open"}), "must be 5 angles in rad"),
    "beyond a limit": (document({"joints": [0, 0, 0, 0, 1e9], "gripper": "open"}),
                       "wrist_rotate 1e+09 rad lies outside its limits"),
    "gripper as a boolean": (document({"joints": [0] * 5, "gripper": True}), 'must be one of "open", "closed"'),
    "gripper unknown": (document({"joints": [0] * 5, "gripper": "half"}), 'not "half"'),
    "gripper as a list": (document({"joints": [0] * 5, "gripper": ["open"]}), 'must be one of "open", "closed"'),
    "key missing": (document({"joints": [0] * 5}), "exactly the keys joints, gripper (not so: gripper)"),
    "key misspelt": (document({"joints": [0] * 5, "gripper": "open", "grip": "open"}), "(not so: grip)"),
    "waypoint not an object": (document([0, 0, 0, 0, 0]), "waypoint 1 must be a JSON object"),
    "waypoints not a list": (json.dumps({"format": "armlab-waypoints", "version": 1, "waypoints": {"a": 1}}),
                             "waypoints must be a list"),
    "NaN angle": (document(GOOD).replace("0.1", "NaN"), "NaN is not a number"),
    "huge number": (document(GOOD).replace("0.1", "1e999"), "too large"),
}


@pytest.mark.parametrize("case", BAD, ids=list(BAD))
def test_a_wrongly_typed_or_out_of_range_waypoint_file_loads_nothing(tmp_path, case):
    text, says = BAD[case]
    path = tmp_path / "taught.json"
    path.write_text(text)
    teacher = Teacher()
    teacher.waypoints = list(KEPT)
    with pytest.raises(BadFileError) as error:
        teacher.load(path)
    message = str(error.value)
    assert str(path) in message and says in message and "\n" not in message
    assert teacher.waypoints == KEPT and path.read_text() == text


def test_an_oversized_waypoint_file_is_refused_saying_the_limit(tmp_path):
    path = tmp_path / "huge.json"
    path.write_text(document(GOOD))
    subprocess.run(["truncate", "-s", "100M", str(path)], check=True)  # sparse: no time, no disk space
    teacher = Teacher()
    teacher.waypoints = list(KEPT)
    with pytest.raises(BadFileError, match=r"is 100 MB, more than the 1 MB a waypoint file may be"):
        teacher.load(path)
    assert teacher.waypoints == KEPT


def test_integers_and_the_limits_themselves_are_accepted(tmp_path):
    path = tmp_path / "edges.json"
    path.write_text(document({"joints": [0, 1, -1, 0, 3], "gripper": "closed"},
                             {"joints": [-3.1415, -1.88, 1.62, 2.14, 0.0], "gripper": "open"}))
    teacher = Teacher()
    teacher.load(path)
    assert teacher.waypoints == [Waypoint((0, 1, -1, 0, 3), "closed"),
                                 Waypoint((-3.1415, -1.88, 1.62, 2.14, 0.0), "open")]
