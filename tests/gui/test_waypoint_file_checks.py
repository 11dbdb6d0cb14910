"""Loading waypoints from the window: a file with wrongly typed values or too big to read is refused with one
status line naming it, and the waypoints already loaded stay."""

import json
import subprocess

from gui_helpers import wait_status

from armlab.tasks.teach import Waypoint


def waypoint_file(path, *joint_lists):
    path.write_text(json.dumps({"format": "armlab-waypoints", "version": 1,
                                "waypoints": [{"joints": q, "gripper": "open"} for q in joint_lists]}))
    return path


def test_a_bad_waypoint_file_is_refused_and_the_loaded_waypoints_stay(qtbot, window, tmp_path):
    good = waypoint_file(tmp_path / "good.json", [0.1, 0.2, 0.3, 0.4, 0.5], [0.0, -0.2, 0.1, 0.6, 0.3])
    window.load_waypoints(good)
    wait_status(qtbot, window, "2 waypoints loaded")
    loaded = list(window.teacher.waypoints)
    assert loaded[0] == Waypoint((0.1, 0.2, 0.3, 0.4, 0.5), "open")

    oversized = waypoint_file(tmp_path / "oversized.json", [0.0] * 5)
    subprocess.run(["truncate", "-s", "100M", str(oversized)], check=True)  # sparse: no time, no disk space
    bad = {
        "strings.json": (waypoint_file(tmp_path / "strings.json", ["0.1", "0.2", "0.3", "0.4", "0.5"]),
                         "must be a finite number"),
        "booleans.json": (waypoint_file(tmp_path / "booleans.json", [True, False, True, False, True]),
                          "must be a finite number"),
        "object.json": (waypoint_file(tmp_path / "object.json", {"waist": 0.1}), "joints must be a list"),
        "oversized.json": (oversized, "more than the 1 MB a waypoint file may be"),
    }
    for name, (path, says) in bad.items():
        window.load_waypoints(path)
        status = wait_status(qtbot, window, name)
        assert says in status and "\n" not in status and "Traceback" not in status
        assert window.teacher.waypoints == loaded
