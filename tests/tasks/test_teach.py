"""Teach and repeat: file round trip, a corrupt file, the moving time of a replay, and the handout's block swap
replayed 10 times."""

import json
import math

import numpy as np
import pytest

from armlab.errors import BadFileError
from armlab.hardware.sim.objects import SimObject, default_dims
from armlab.kinematics.grasp import plan_grasp
from armlab.tasks.basic import initialize
from armlab.tasks.teach import Teacher, Waypoint, load_waypoints, repeat, start_teaching

A, B, VIA = (-100.0, 225.0), (100.0, 225.0), (250.0, 75.0)
GRASP_Z, RELEASE_Z, ABOVE_Z = 24.0, 28.0, 100.0


def _q(xy, z):
    plan = plan_grasp(xy[0], xy[1], z, 0.0)
    assert plan.ok, plan.reason
    return plan.q


def _carry(src, dst):
    """The waypoints a person teaches to carry a block from ``src`` to ``dst`` (x, y mm)."""
    return [(_q(src, ABOVE_Z), "open"), (_q(src, GRASP_Z), "open"), (_q(src, GRASP_Z), "closed"),
            (_q(src, ABOVE_Z), "closed"), (_q(dst, ABOVE_Z), "closed"), (_q(dst, RELEASE_Z), "closed"),
            (_q(dst, RELEASE_Z), "open"), (_q(dst, ABOVE_Z), "open")]


def test_waypoints_round_trip(tmp_path):
    teacher = Teacher()
    teacher.waypoints = [Waypoint((0.1, 0.2, -0.3, 0.4, 0.0), "open"), Waypoint((0.0, 0.5, 0.1, 1.0, -0.2), "closed")]
    path = tmp_path / "waypoints.json"
    teacher.save(path)
    document = json.loads(path.read_text())
    assert document["format"] == "armlab-waypoints" and document["version"] == 1
    other = Teacher()
    other.load(path)
    assert other.waypoints == teacher.waypoints


@pytest.mark.parametrize("text", ["{not json", '{"format": "armlab-waypoints", "version": 1, "waypoints": '
                                  '[{"joints": [0, 0, 0], "gripper": "open"}]}',
                                  '{"format": "armlab-waypoints", "version": 1, "waypoints": '
                                  '[{"joints": [0, 9, 0, 0, 0], "gripper": "open"}]}',
                                  '{"format": "something-else", "version": 1, "waypoints": []}'])
def test_a_bad_file_loads_nothing(tmp_path, text):
    path = tmp_path / "bad.json"
    path.write_text(text)
    teacher = Teacher()
    teacher.waypoints = [Waypoint((0.0,) * 5, "open")]
    with pytest.raises(BadFileError, match="bad.json"):
        teacher.load(path)
    assert teacher.waypoints == [Waypoint((0.0,) * 5, "open")]
    assert path.read_text() == text


def test_a_repeat_takes_the_moving_time_to_each_waypoint(make_station, run):
    """Every move of a replay lasts the moving time asked for (3 s of the station's clock), short moves too."""
    station = make_station([], calibrate=False)
    assert "initialised" in run(station, "initialize", initialize(station))
    waypoints = [Waypoint((0.3, 0.0, 0.0, 0.5, 0.0)), Waypoint((0.2, 0.1, 0.0, 0.5, 0.0), "closed"),
                 Waypoint((-0.4, 0.1, 0.1, 0.6, 0.2), "closed")]
    reached = []
    station.machine.subscribe(lambda _, status: status.startswith("Repeat: cycle") and reached.append(
        station.clock.now()))
    status = run(station, "repeat", repeat(station, waypoints, cycles=2, moving_time_s=3.0))
    assert "Repeated 3 waypoints 2 time(s)" in status
    steps = np.diff([*reached, station.clock.now()])
    assert len(steps) == 6 and np.all(steps >= 3.0), steps
    np.testing.assert_allclose(station.arm.state.positions, waypoints[-1].joints, atol=0.03)


def test_a_repeat_accelerates_for_the_accel_time_asked_for(make_station, run):
    """A long accel time starts the move gently: a quarter of a 3 s move in, the waist has turned less than with a
    short one (the station's clock)."""
    turned = {}
    for accel_s in (0.3, 1.4):
        station = make_station([], calibrate=False)
        run(station, "initialize", initialize(station))
        start = station.arm.state.positions[0]
        samples = []
        station.machine.subscribe(lambda _, status, st=station, seen=samples: status.startswith("Repeat: cycle")
                                  and seen.append(st.clock.now()))
        routine = repeat(station, [Waypoint((0.8, 0.0, 0.0, 0.5, 0.0))], cycles=1, moving_time_s=3.0,
                         accel_time_s=accel_s)
        station.machine.start("repeat", routine, "repeat")
        while not samples or station.clock.now() < samples[0] + 0.75:
            station.machine.tick()
            station.clock.sleep(0.005)
        turned[accel_s] = abs(station.arm.state.positions[0] - start)
        station.machine.stop()
    assert turned[1.4] < 0.7 * turned[0.3], turned


def test_the_swap_taught_once_repeats_ten_times(make_station, run, tmp_path):
    dims = default_dims("cube", "large")
    scene = [SimObject(1, "cube", "red", "large", *A, 0.0, 0.0, dims),
             SimObject(2, "cube", "blue", "large", *B, 0.0, 0.0, dims)]
    station = make_station(scene, calibrate=False)
    assert "initialised" in run(station, "initialize", initialize(station))
    assert "Torque off" in run(station, "teach", start_teaching(station))
    teacher = Teacher()
    for q, gripper in _carry(A, VIA) + _carry(B, A) + _carry(VIA, B):
        station.workcell.guide_by_hand(q)
        station.arm.next_state(2.0)
        station.arm.next_state(2.0)
        teacher.gripper = gripper
        recorded = teacher.record(station)
        np.testing.assert_allclose(recorded.joints, q, atol=0.01)
    teacher.save(tmp_path / "swap.json")
    waypoints = load_waypoints(tmp_path / "swap.json")
    world = station.workcell.world
    for cycle in range(10):
        status = run(station, "repeat", repeat(station, waypoints, cycles=1, moving_time_s=1.0))
        assert "Repeated" in status, f"cycle {cycle + 1}: {status}"
        red, blue = world.get(1), world.get(2)
        expect_red, expect_blue = (B, A) if cycle % 2 == 0 else (A, B)
        for block, spot in ((red, expect_red), (blue, expect_blue)):
            assert block.upright and block.z == pytest.approx(0.0, abs=1.0), f"cycle {cycle + 1}: {block}"
            assert math.hypot(block.x - spot[0], block.y - spot[1]) < 15.0, f"cycle {cycle + 1}: {block}"
