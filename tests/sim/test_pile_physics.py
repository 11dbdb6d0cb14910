"""A pile held by its base block in the workcell world: it rides with the tip only while it stays stable, and
tips over when the tip accelerates or tilts it too much or sets it down off its support. Driven through
``World.step`` with joint trajectories from the real IK, the arm ideal so the tip is where FK puts it."""

import math

import numpy as np
import pytest

from armlab.hardware.sim.arm_model import ArmImperfections
from armlab.hardware.sim.objects import SimObject, default_dims
from armlab.hardware.sim.pile import TipMotion
from armlab.hardware.sim.world import World
from armlab.kinematics.fk import fk_pox
from armlab.kinematics.grasp import plan_grasp
from armlab.kinematics.gripper import OPEN_ANGLE, angle_from_opening
from armlab.kinematics.ik import solve_ik

EDGE = 38.0
PILE_XY = (0.0, 330.0)
"""Far enough out for a horizontal grip of a block on the board."""
TURN = math.radians(60.0)


def cube(oid, x, y, z, yaw=0.0):
    return SimObject(oid, "cube", "red", "large", x, y, z, yaw, default_dims("cube", "large"))


def pile(n, x=PILE_XY[0], y=PILE_XY[1], first_id=1, yaw=0.0):
    return [cube(first_id + k, x, y, k * EDGE, yaw) for k in range(n)]


def horizontal(x, y, z, current=None):
    """Joints (rad) with the tip at (x, y, z) mm, the gripper level and the fingers across the reach."""
    return solve_ik((x, y, z), 0.0, 0.0, current=current).best


class Arm:
    """Steps the world at 100 Hz of simulated time along smooth joint trajectories."""

    def __init__(self, world):
        self.world, self.t, self.angle, self.q = world, 0.0, OPEN_ANGLE, None

    def step(self):
        self.t += 0.01
        self.world.step(self.q, self.angle, self.t)

    def move(self, goal, seconds):
        """Go to joints ``goal`` along a quintic (rest to rest) in ``seconds``."""
        start = self.q if self.q is not None else np.asarray(goal)
        n = max(1, round(seconds / 0.01))
        for k in range(1, n + 1):
            s = k / n
            self.q = start + (np.asarray(goal) - start) * (10 * s**3 - 15 * s**4 + 6 * s**5)
            self.step()

    def grip(self, width=EDGE):
        for a in np.linspace(OPEN_ANGLE, angle_from_opening(width), 30):
            self.angle = a
            self.step()

    def release(self):
        for a in np.linspace(self.angle, OPEN_ANGLE, 20):
            self.angle = a
            self.step()

    def turned(self, angle):
        q = self.q.copy()
        q[0] += angle
        return q


def lifted_pile(n):
    """A world with an ``n``-high pile gripped level by its base block and lifted 60 mm."""
    world = World(pile(n), imperfections=ArmImperfections.ideal())
    arm = Arm(world)
    arm.move(horizontal(*PILE_XY, EDGE / 2), 0.01)
    arm.grip()
    assert world.held_id == 1
    arm.move(horizontal(*PILE_XY, EDGE / 2 + 60.0, arm.q), 2.0)
    return world, arm


def standing_on_each_other(world, ids):
    blocks = [world.get(i) for i in ids]
    return all(b.upright for b in blocks) and all(
        upper.bottom == pytest.approx(lower.top, abs=0.5) and math.hypot(upper.x - lower.x, upper.y - lower.y) < 1.0
        for lower, upper in zip(blocks, blocks[1:], strict=False))


def topples(world):
    return [e.object_id for e in world.events if e.kind == "topple"]


def test_a_six_high_pile_carried_slowly_arrives_intact():
    world, arm = lifted_pile(6)
    arm.move(arm.turned(TURN), 4.0)
    arm.move(arm.q, 0.5)
    assert standing_on_each_other(world, range(1, 7)) and not topples(world)
    tip = fk_pox(arm.q)[:3, 3]
    assert (world.get(6).x, world.get(6).y) == pytest.approx((tip[0], tip[1]), abs=1.0)


def test_the_same_pile_started_sharply_tips_and_scatters():
    world, arm = lifted_pile(6)
    arm.move(arm.turned(TURN), 0.5)
    fallen = topples(world)
    assert fallen and 1 not in fallen and world.held_id == 1
    for oid in fallen:
        block = world.get(oid)
        assert not block.upright and block.bottom < 4 * EDGE
    assert world.payload() < 6 * world.get(1).mass()


@pytest.mark.parametrize("tilt_deg, tips", [(8.0, False), (15.0, True)])
def test_tilting_the_gripper_past_the_piles_tipping_angle_tips_it(tilt_deg, tips):
    """Six high, gripped at the base: the five above tip at atan((38/2)/(190/2)) = 11.3° from upright."""
    world, arm = lifted_pile(6)
    tilted = arm.q.copy()
    tilted[3] += math.radians(tilt_deg)
    arm.move(tilted, 4.0)
    assert bool(topples(world)) == tips
    assert standing_on_each_other(world, range(1, 7)) != tips


def test_the_camera_sees_a_held_pile_lean_with_the_tilt_while_the_physics_keeps_it_upright():
    world, arm = lifted_pile(6)
    tilted = arm.q.copy()
    tilted[3] += math.radians(5.0)  # the wrist tips the gripper 5° further down: the pile leans out
    arm.move(tilted, 4.0)
    seen = {o.id: o for o in world.objects}
    out = np.array(PILE_XY) / np.linalg.norm(PILE_XY)
    rise = world.get(6).z - world.get(1).z
    lean = (np.array([seen[6].x, seen[6].y]) - [seen[1].x, seen[1].y]) @ out
    assert lean == pytest.approx(rise * math.sin(math.radians(5.0)), abs=1.0)
    assert (world.get(6).x, world.get(6).y) == pytest.approx((world.get(1).x, world.get(1).y), abs=0.5)
    arm.release()
    assert {o.id: (o.x, o.y) for o in world.objects} == {o.id: (o.x, o.y) for o in (world.get(i) for i in range(1, 7))}


@pytest.mark.parametrize("offset, stays", [(0.0, True), (20.0, False)])
def test_a_pile_set_down_off_centre_on_a_tower_topples(offset, stays):
    """The pile comes down square on a two-block tower, ``offset`` mm nearer the arm than the tower's centre."""
    heading = math.pi / 2 + TURN
    reach = math.hypot(*PILE_XY)
    tower_xy = ((reach + offset) * math.cos(heading), (reach + offset) * math.sin(heading))
    world = World(pile(6) + pile(2, *tower_xy, first_id=11, yaw=TURN), imperfections=ArmImperfections.ideal())
    arm = Arm(world)
    arm.move(horizontal(*PILE_XY, EDGE / 2), 0.01)
    arm.grip()
    arm.move(horizontal(*PILE_XY, 2 * EDGE + EDGE / 2 + 15.0, arm.q), 3.0)
    arm.move(arm.turned(TURN), 5.0)
    over = np.array([reach * math.cos(heading), reach * math.sin(heading)])
    arm.move(horizontal(*over, 2 * EDGE + EDGE / 2 + 1.0, arm.q), 3.0)
    assert standing_on_each_other(world, range(1, 7)) and not topples(world)
    arm.release()
    assert world.held_id is None
    assert standing_on_each_other(world, [11, 12, *range(1, 7)]) == stays
    assert bool(topples(world)) != stays
    if not stays:
        assert all(world.get(i).top < 5 * EDGE for i in range(1, 7))


def test_a_single_held_block_rides_rigidly_however_sharply_the_tip_moves():
    world = World([cube(1, *PILE_XY, 0.0)], imperfections=ArmImperfections.ideal())
    arm = Arm(world)
    arm.move(horizontal(*PILE_XY, EDGE / 2), 0.01)
    arm.grip()
    arm.move(horizontal(*PILE_XY, EDGE / 2 + 150.0, arm.q), 0.2)
    arm.move(arm.turned(TURN), 0.3)
    tilted = arm.q.copy()
    tilted[3] += math.radians(20.0)
    arm.move(tilted, 0.3)
    block, tip = world.get(1), fk_pox(arm.q)[:3, 3]
    assert world.held_id == 1 and block.upright and not topples(world)
    assert (block.x, block.y, block.z + EDGE / 2) == pytest.approx(tuple(tip), abs=0.5)
    arm.release()
    landed = world.get(1)
    assert (landed.x, landed.y, landed.yaw, landed.bottom) == pytest.approx((block.x, block.y, block.yaw, 0.0))


def test_blocks_set_on_others_rest_a_few_mm_and_under_two_degrees_off():
    """Seven blocks taken from a row and each set down from 1 mm above the pile come to rest a few mm and
    under 2° off where they were let go."""
    row = [cube(100 + k, -150.0 + 50.0 * k, 200.0, 0.0) for k in range(7)]
    world = World([cube(1, 0.0, 300.0, 0.0), *row], imperfections=ArmImperfections.ideal(), seed=3)
    arm = Arm(world)
    high = 320.0
    for block in row:
        arm.move(plan_grasp(block.x, block.y, high, current=arm.q).q, 2.0)
        arm.move(plan_grasp(block.x, block.y, EDGE - 15.0, current=arm.q).q, 1.0)
        arm.grip()
        arm.move(plan_grasp(block.x, block.y, high, current=arm.q).q, 1.0)
        top = max(o.top for o in world.objects if math.hypot(o.x, o.y - 300.0) < 30.0)
        arm.move(plan_grasp(0.0, 300.0, high, current=arm.q).q, 2.0)
        arm.move(plan_grasp(0.0, 300.0, top + 1.0 + EDGE - 15.0, current=arm.q).q, 1.0)
        arm.release()
        arm.move(plan_grasp(0.0, 300.0, high, current=arm.q).q, 1.0)
    blocks = [world.get(1), *(world.get(b.id) for b in row)]
    assert all(b.upright for b in blocks) and not topples(world)
    pairs = list(zip(blocks, blocks[1:], strict=False))
    assert all(upper.bottom == pytest.approx(lower.top, abs=0.5) for lower, upper in pairs)
    steps = [math.hypot(b.x - a.x, b.y - a.y) for a, b in pairs]
    assert 0.3 < max(steps) <= 3.0 * math.sqrt(2) + 1e-9
    turns = [abs(math.remainder(b.yaw - a.yaw, math.pi / 2)) for a, b in pairs]
    assert 0.0 < max(turns) <= math.radians(2.0) + 1e-9


def test_the_tip_acceleration_is_measured_over_simulated_time():
    motion = TipMotion()
    for k in range(40):
        t = 0.01 * k
        motion.add(t, np.array([0.5 * 2000.0 * t * t, 0.0, 100.0]))
    assert motion.acceleration() == pytest.approx([2000.0, 0.0, 0.0], abs=1e-6)
    motion.restart()
    assert not motion.acceleration().any()
