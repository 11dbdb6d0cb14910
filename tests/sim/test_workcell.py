"""The workcell end to end: the real RX200 driver (dynamixel-sdk over the virtual chain's pty) picks, carries and
places a block while the physics thread steps the world; the gripper stalls on the block's width."""

import numpy as np
import pytest

from armlab.hardware.arm import RX200Driver
from armlab.hardware.sim.arm_model import ArmImperfections
from armlab.hardware.sim.objects import SimObject, default_dims
from armlab.hardware.sim.sim_board import ELEVATED_TAG_SPOTS
from armlab.hardware.sim.workcell import Workcell
from armlab.kinematics.grasp import plan_grasp
from armlab.sim_clock import SimClock


def wait_for(clock, predicate, timeout):
    deadline = clock.now() + timeout
    while clock.now() < deadline:
        if predicate():
            return True
        clock.sleep(0.01)
    return False


def test_arm_state_reads_the_servos_and_applies_the_imperfections():
    target = np.array([0.3, 0.2, -0.1, 0.4, 0.0])
    cells = [Workcell(imperfections=ArmImperfections.ideal()), Workcell(seed=3)]
    for cell in cells:
        cell.guide_by_hand(target)
    (ideal, opening), (realistic, _) = (cell.arm_state() for cell in cells)
    assert ideal == pytest.approx(target, abs=2e-3)
    assert 30.0 < opening < 74.0
    assert 1e-3 < np.abs(realistic - ideal).max() < 0.05


def test_the_driver_picks_and_places_a_block_in_the_simulated_workcell():
    clock = SimClock()
    block = SimObject(1, "cube", "green", "large", 0.0, 250.0, 0.0, 0.2, default_dims("cube"))
    with Workcell(clock=clock, scene=[block], imperfections=ArmImperfections.ideal()) as cell:
        arm = RX200Driver(cell.port_name, clock, latency_ms=0.5).start()
        try:
            if not arm.torque_enabled:
                arm.torque_on()
            arm.gripper_open(1.0)
            for z in (90.0, 22.0):
                arm.set_positions(plan_grasp(0.0, 250.0, z, 0.2).q, moving_time=2.5, accel_time=0.5)
                clock.sleep(2.8)
            assert cell.world.held_id is None and not cell.world.events
            arm.gripper_close(1.0)
            assert wait_for(clock, lambda: arm.gripper_status == "holding", 3.0), arm.gripper_status
            assert cell.world.held_id == 1
            assert arm.grasp_confirmed(37.0, 39.0), arm.gripper_opening_mm
            arm.set_positions(plan_grasp(-120.0, 220.0, 100.0, 0.0).q, moving_time=2.5, accel_time=0.5)
            clock.sleep(2.8)
            carried = cell.world.get(1)
            assert carried.bottom > 50.0 and carried.x == pytest.approx(-120.0, abs=1.0)
            arm.gripper_open(1.0)
            assert wait_for(clock, lambda: cell.world.held_id is None, 3.0)
            clock.sleep(0.1)
            placed = cell.world.get(1)
            assert placed.z == 0.0 and (placed.x, placed.y) == pytest.approx((-120.0, 220.0), abs=1.0)
            assert [e.kind for e in cell.world.events] == ["grasp", "release", "drop"]
        finally:
            arm.stop()


def test_elevated_tags_stand_on_pedestals_in_the_world():
    cell = Workcell(tag_spots=ELEVATED_TAG_SPOTS)
    tags = {t.id: t for t in cell.world.tags}
    assert sorted(tags) == [1, 2, 3, 4, 5, 6, 7, 8]
    pedestals = [o for o in cell.world.objects if o.kind == "pedestal"]
    assert len(pedestals) == 4
    assert all(
        any(p.top == pytest.approx(t.z) and (p.x, p.y) == (t.x, t.y) for p in pedestals)
        for t in tags.values()
        if t.id > 4
    )
