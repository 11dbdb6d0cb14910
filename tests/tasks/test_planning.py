"""Pick and place from detections on the simulated arm (realistic imperfections): recovery from a missed
grasp (also one off the tip across the fingers) and from an occupied target, an unreachable target that moves
nothing, and placements checked by one look after a pass."""

import math

import numpy as np

from armlab.hardware.sim.arm_model import ArmImperfections
from armlab.hardware.sim.objects import SimObject, default_dims
from armlab.planning.correction import Correction
from armlab.planning.motion import current_joints
from armlab.planning.planner import Planner, PlannerParts
from armlab.tasks.arrange import arrange
from armlab.tasks.layouts import Slot

LARGE = default_dims("cube", "large")
TARGET = (150.0, -60.0)
SPARE = [(-150.0, 200.0), (-200.0, 150.0)]


def _near(obj, xy, tolerance=12.0):
    return math.hypot(obj.x - xy[0], obj.y - xy[1]) < tolerance


def test_a_missed_grasp_is_retried_after_looking_again(make_station, run):
    station = make_station([SimObject(1, "cube", "red", "large", 200.0, 200.0, 0.0, 0.3, LARGE)])
    planner = Planner(PlannerParts.of(station))
    world = station.workcell.world

    def scenario():
        yield from planner.look()
        block = planner.scene.find("red", "large")
        world.move(1, x=block.x + 70.0)  # the block slides away after it was seen
        placed = yield from planner.transfer(block, *TARGET, 0.0)
        return f"placed at {placed.x:.0f}, {placed.y:.0f}"

    status = run(station, "click_grab", scenario())
    assert status.startswith("placed"), (status, world.objects, world.events)
    red = world.get(1)
    assert red.upright and red.z == 0.0 and _near(red, TARGET), red
    assert [e.kind for e in world.events].count("grasp") == 1


def test_an_occupied_target_is_cleared_first(make_station, run):
    station = make_station([SimObject(1, "cube", "red", "large", 200.0, 200.0, 0.0, 0.0, LARGE),
                            SimObject(2, "cube", "blue", "large", *TARGET, 0.0, 0.2, LARGE)])
    planner = Planner(PlannerParts.of(station))

    def scenario():
        yield from planner.look()
        yield from planner.transfer(planner.scene.find("red", "large"), *TARGET, 0.0, spare_spots=SPARE)
        return "done"

    assert run(station, "click_grab", scenario()) == "done"
    red, blue = station.workcell.world.get(1), station.workcell.world.get(2)
    assert red.upright and red.z == 0.0 and _near(red, TARGET), red
    assert blue.upright and blue.z == 0.0 and any(_near(blue, spot) for spot in SPARE), blue


def test_an_unreachable_target_moves_nothing_and_says_why(make_station, run):
    station = make_station([SimObject(1, "cube", "red", "large", 200.0, 200.0, 0.0, 0.0, LARGE)])
    planner = Planner(PlannerParts.of(station))
    seen = {}

    def scenario():
        yield from planner.look()
        seen["q"] = current_joints(station)
        yield from planner.transfer(planner.scene.find("red", "large"), 650.0, 0.0, 0.0)

    status = run(station, "click_place", scenario())
    assert "cannot reach (650, 0" in status and "nothing moved" in status, status
    np.testing.assert_allclose(current_joints(station), seen["q"], atol=0.02)
    assert _near(station.workcell.world.get(1), (200.0, 200.0), 1.0)


def test_unconfirmed_placements_are_seen_once_after_the_pass(make_station, run):
    station = make_station([SimObject(1, "cube", "red", "large", 200.0, 200.0, 0.0, 0.0, LARGE),
                            SimObject(2, "cube", "blue", "large", -200.0, 200.0, 0.0, 0.3, LARGE)])
    planner = Planner(PlannerParts.of(station))
    slots = [Slot(*TARGET, "large"), Slot(-TARGET[0], TARGET[1], "large")]
    looks = []
    look = planner.look

    def counted_look():
        looks.append(station.clock.now())
        return (yield from look())

    planner.look = counted_look

    def scenario():
        yield from planner.look()
        return (yield from arrange(planner, slots, SPARE, station.clock.now() + 300.0, confirm=False))

    status = run(station, "click_grab", scenario())
    assert status == "2 of 2 slots filled", status
    assert len(looks) == 2, looks  # the first look and one after the pass, none per placement
    world = station.workcell.world
    for slot in slots:
        assert any(o.upright and o.z == 0.0 and _near(o, (slot.x, slot.y)) for o in world.objects), world.objects


def test_a_block_on_another_far_out_is_grasped_clear_of_the_one_below(make_station, run):
    """At 345 mm this realistic arm (seed 13) stands 15 mm low, twice a small block's grasp depth: the camera
    sees it at the approach and the fingers close higher, clear of the block under it."""
    small = default_dims("cube", "small")
    station = make_station([SimObject(1, "cube", "red", "large", -345.0, 0.0, 0.0, 0.1, LARGE),
                            SimObject(2, "cube", "green", "small", -345.0, 0.0, LARGE[2], 0.1, small)], seed=13)
    planner = Planner(PlannerParts.of(station))
    said = []
    station.machine.subscribe(lambda state, message: said.append(message))

    def scenario():
        yield from planner.look()
        yield from planner.transfer(planner.scene.find("green", "small"), -150.0, 200.0, 0.0)
        return "done"

    assert run(station, "click_grab", scenario()) == "done"
    world = station.workcell.world
    red, green = world.get(1), world.get(2)
    assert not [e for e in world.events if e.object_id == 1], world.events  # the one below was never touched
    assert red.upright and _near(red, (-345.0, 0.0), 1.0), red
    assert green.upright and green.z == 0.0 and _near(green, (-150.0, 200.0)), green
    assert any("grasping higher" in m for m in said), said


def test_a_grasp_missed_across_the_fingers_is_taken_across_the_other_faces(make_station, run):
    """On an exact arm, a correction 14 mm wrong along the reach sends the tip beside a small block across the
    fingers (the least wrist turn closes them across the reach): the pads miss it. The next grasp closes them
    along the reach, and the fingers take the same 14 mm up; set back down, the block shows the error, and the
    last grasp, across the usual faces, is centred."""
    small = default_dims("cube", "small")
    station = make_station([SimObject(1, "cube", "green", "small", 150.0, 150.0, 0.0, math.pi / 4, small)],
                           imperfections=ArmImperfections.ideal())
    world = station.workcell.world
    planner = Planner(PlannerParts.of(station), correction=Correction(theta=np.array([14.0, 0, 0, 0, 0, 0, 0])))
    said = []
    station.machine.subscribe(lambda state, message: said.append(message))

    def scenario():
        yield from planner.look()
        placed = yield from planner.transfer(planner.scene.find("green", "small"), *TARGET, 0.0)
        return f"placed at {placed.x:.0f}, {placed.y:.0f}"

    status = run(station, "click_grab", scenario())
    assert status.startswith("placed"), (status, said, world.events)
    assert sum("missed the green small block" in m for m in said) == 1, said
    assert [e.kind for e in world.events].count("grasp") == 2, world.events
    assert "collision" not in [e.kind for e in world.events], world.events
    assert np.linalg.norm(planner.correction.error_at(150.0, 150.0, 20.0)) < 3.0, planner.correction.theta
    assert _near(world.get(1), TARGET, 5.0), world.get(1)
