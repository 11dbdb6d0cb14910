"""The workcell world: grasp, carry, release, stacking, toppling, collisions, the gripper stall and the arm's
imperfections, driven through ``World.step`` with joint angles from the real IK."""

import math

import numpy as np
import pytest

from armlab.board import DEFAULT_BOARD
from armlab.hardware.sim import props
from armlab.hardware.sim.arm_model import ArmImperfections
from armlab.hardware.sim.objects import COLORS, SimObject, default_dims, overlap_area
from armlab.hardware.sim.sim_board import elevated_tags, horizontal_lines, vertical_lines
from armlab.hardware.sim.world import World
from armlab.kinematics.fk import fk_pox
from armlab.kinematics.geometry import SLEEP
from armlab.kinematics.grasp import plan_grasp
from armlab.kinematics.gripper import CLOSED_ANGLE, OPEN_ANGLE, angle_from_opening, opening_from_angle

SHUT = angle_from_opening(15.0)
"""A gripper angle past the fingers' 30 mm limit: closing onto a small block, the block stops them first."""


class RecordingGripper:
    """Test double for the gripper servo (another unit, tested on its own and end to end in test_workcell):
    records stall limits and, like the real servo, cannot close below the latest one."""

    def __init__(self):
        self.limits = []

    def set_stall_limit(self, angle):
        self.limits.append(angle)

    @property
    def limit(self):
        return self.limits[-1] if self.limits else None

    def clamp(self, angle):
        return angle if self.limit is None else max(angle, self.limit)


def cube(oid, x, y, z=0.0, yaw=0.0, size="large", color="red", kind="cube"):
    return SimObject(oid, kind, color, size, x, y, z, yaw, default_dims(kind, size))


class Driver:
    """Moves the ideal arm tip top-down to positions (mm) with the fingers across a given yaw and steps the
    world at 100 Hz of virtual time."""

    def __init__(self, world, gripper):
        self.world, self.gripper = world, gripper
        self.t = 0.0
        self.angle = OPEN_ANGLE
        self.q = None

    def to(self, x, y, z, yaw=0.0, steps=1):
        plan = plan_grasp(x, y, z, yaw)
        assert plan.ok, plan.reason
        start = self.q if self.q is not None else plan.q
        for k in range(1, steps + 1):
            self.q = start + (plan.q - start) * k / steps
            self.step()

    def step(self):
        self.t += 0.01
        self.world.step(self.q, self.gripper.clamp(self.angle), self.t)

    def close(self, steps=40):
        for a in np.linspace(self.angle, SHUT, steps):
            self.angle = self.gripper.clamp(a)
            self.step()

    def open(self, steps=20):
        for a in np.linspace(self.angle, OPEN_ANGLE, steps):
            self.angle = a
            self.step()


@pytest.fixture
def rig():
    def make(*objects):
        gripper = RecordingGripper()
        world = World(objects, imperfections=ArmImperfections.ideal(), gripper_servo=gripper)
        return world, Driver(world, gripper), gripper

    return make


def kinds(world):
    return [e.kind for e in world.events]


def pick(driver, x, y, top, yaw=0.0, depth=15.0):
    driver.to(x, y, top + 60, yaw)
    driver.to(x, y, top - depth, yaw, steps=30)
    driver.close()


# --- grasp, carry, release -------------------------------------------------------------------------------------


def test_closing_across_a_block_stalls_at_its_width_and_grasps_it(rig):
    world, drv, gripper = rig(cube(1, 0, 250, yaw=0.3))
    drv.to(0, 250, 100, 0.3)
    assert gripper.limit is None
    drv.to(0, 250, 20, 0.3, steps=30)
    assert gripper.limit == pytest.approx(angle_from_opening(38.0))
    assert world.held_id is None and "collision" not in kinds(world)
    drv.close()
    assert world.held_id == 1
    assert opening_from_angle(drv.angle) == pytest.approx(38.0, abs=0.01)
    assert [e.kind for e in world.events] == ["grasp"]


def test_a_held_block_moves_rigidly_with_the_tip(rig):
    world, drv, _ = rig(cube(1, 0, 250, yaw=0.3))
    pick(drv, 0, 250, 38.0, 0.3)
    drv.to(120, 300, 150, 0.3 + 0.4, steps=20)
    block = world.get(1)
    tip = fk_pox(drv.q)[:3, 3]
    assert (block.x, block.y) == pytest.approx((tip[0], tip[1]), abs=0.5)
    assert block.top - tip[2] == pytest.approx(15.0, abs=0.5)
    assert math.remainder(block.yaw - 0.7, math.pi / 2) == pytest.approx(0.0, abs=1e-6)


def test_release_drops_onto_the_board_keeping_x_y_and_yaw(rig):
    world, drv, gripper = rig(cube(1, 0, 250, yaw=0.3))
    pick(drv, 0, 250, 38.0, 0.3)
    drv.to(-150, 200, 120, 0.1, steps=20)
    carried = world.get(1)
    drv.open()
    dropped = world.get(1)
    assert world.held_id is None
    assert dropped.z == pytest.approx(0.0) and dropped.tilt == 0.0
    assert (dropped.x, dropped.y, dropped.yaw) == pytest.approx((carried.x, carried.y, carried.yaw))
    assert kinds(world)[-2:] == ["release", "drop"]
    assert None in gripper.limits[gripper.limits.index(angle_from_opening(38.0)) :]


def test_a_block_released_on_another_stays_on_it(rig):
    world, drv, _ = rig(cube(1, 0, 250), cube(2, 150, 250, color="blue"))
    pick(drv, 0, 250, 38.0)
    drv.to(150, 250, 130, steps=20)
    drv.to(153, 252, 38 + 38 - 15 + 2, steps=20)
    drv.open()
    placed = world.get(1)
    assert placed.z == pytest.approx(38.0) and placed.tilt == 0.0
    assert (placed.x, placed.y) == pytest.approx((153, 252), abs=0.5)
    assert "topple" not in kinds(world)


def test_a_held_block_pressed_onto_a_support_slips_up_instead_of_sinking(rig):
    world, drv, _ = rig(cube(1, 0, 250), cube(2, 150, 250, color="blue"))
    pick(drv, 0, 250, 38.0)
    drv.to(150, 250, 130, steps=20)
    drv.to(150, 250, 40, steps=40)
    assert world.get(1).bottom == pytest.approx(38.0, abs=0.5)


def test_grasping_the_lower_block_lifts_the_one_on_top(rig):
    world, drv, _ = rig(cube(1, 0, 250), cube(2, 0, 250, z=38.0, size="small", color="blue"))
    drv.to(0, 250, 150)
    drv.to(0, 250, 20, steps=40)
    assert world.get(2).z == pytest.approx(38.0)
    drv.close()
    assert world.held_id == 1
    drv.to(0, 250, 120, steps=20)
    assert world.get(2).bottom == pytest.approx(world.get(1).top)
    assert (world.get(2).x, world.get(2).y) == pytest.approx((world.get(1).x, world.get(1).y))


def test_the_fingers_centre_an_off_centre_block_as_they_close(rig):
    world, drv, _ = rig(cube(1, 0, 250))
    drv.to(6, 250, 100)
    drv.to(6, 250, 20, steps=30)
    drv.close()
    assert world.held_id == 1
    assert world.get(1).x == pytest.approx(6.0, abs=0.1)


@pytest.mark.parametrize(("dx", "dy", "grasped"), [(14.0, 0.0, True), (-14.0, 0.0, True), (0.0, 14.0, False)])
def test_a_small_block_off_the_tip_is_grasped_when_it_lies_between_the_fingers(rig, dx, dy, grasped):
    """Fingers along x open 54 mm: a 25 mm block 14 mm off along them still fits between them and is pushed
    onto the tip; 14 mm off across them, the pads close past it."""
    world, drv, _ = rig(cube(1, dx, 250 + dy, size="small"))
    pick(drv, 0, 250, 25.0, depth=10.0)
    assert (world.held_id == 1) is grasped
    if grasped:
        assert world.get(1).x == pytest.approx(0.0, abs=0.1)
    assert "collision" not in kinds(world)


@pytest.mark.parametrize(
    ("kind", "size", "width"),
    [("cube", "small", 25.0), ("cylinder", "small", 25.0), ("cube", "large", 38.0)],
)
def test_the_stall_angle_matches_the_width_across_the_fingers(rig, kind, size, width):
    yaw = math.atan2(250, 100) - math.pi / 2
    obj = cube(1, 100, 250, yaw=yaw, size=size, kind=kind)
    world, drv, gripper = rig(obj)
    pick(drv, 100, 250, obj.top, yaw, depth=10.0)
    assert world.held_id == 1
    assert opening_from_angle(gripper.limit) == pytest.approx(width, abs=0.3)


def test_a_block_carried_with_one_on_top_is_set_down_with_it(rig):
    world, drv, _ = rig(cube(1, 0, 250), cube(2, 0, 250, z=38.0, size="small", color="blue"))
    drv.to(0, 250, 150)
    drv.to(0, 250, 20, steps=40)
    drv.close()
    drv.to(-150, 250, 120, steps=20)
    drv.open()
    assert world.get(1).z == 0.0 and world.get(2).z == pytest.approx(38.0)
    assert (world.get(2).x, world.get(2).y) == pytest.approx((world.get(1).x, world.get(1).y))


def test_a_block_released_high_up_falls_and_says_so(rig):
    world, drv, _ = rig(cube(1, 0, 250))
    pick(drv, 0, 250, 38.0)
    drv.to(100, 250, 150, steps=20)
    opened_at = drv.t
    drv.open()
    drop = world.events[-1]
    assert drop.kind == "drop" and drop.object_id == 1 and "fell" in drop.detail
    assert opened_at < drop.time <= drv.t


def test_removing_the_held_block_frees_the_gripper(rig):
    world, drv, gripper = rig(cube(1, 0, 250))
    pick(drv, 0, 250, 38.0)
    world.remove(1)
    assert world.held_id is None and gripper.limit is None


# --- support, toppling -----------------------------------------------------------------------------------------


def test_a_block_placed_a_little_off_centre_stays(rig):
    world, drv, _ = rig(cube(1, 0, 250), cube(2, 150, 250, color="blue"))
    pick(drv, 0, 250, 38.0)
    drv.to(164, 250, 130, steps=20)
    drv.to(164, 250, 38 + 38 - 15 + 1, steps=20)
    drv.open()
    assert world.get(1).z == pytest.approx(38.0) and world.get(1).tilt == 0.0


def test_a_block_released_mostly_overhanging_topples_to_the_board(rig):
    world, drv, _ = rig(cube(1, 0, 250), cube(2, 150, 250, color="blue"))
    pick(drv, 0, 250, 38.0)
    drv.to(175, 250, 130, steps=20)
    drv.to(175, 250, 38 + 38 - 15 + 1, steps=20)
    drv.open()
    fallen = world.get(1)
    assert "topple" in kinds(world)
    assert fallen.tilt == pytest.approx(math.pi / 2)
    assert fallen.bottom == pytest.approx(0.0, abs=1e-6)
    assert fallen.x > 150 + 19 - 1
    assert overlap_area(fallen, world.get(2)) < 1.0


def test_an_arch_released_over_a_semicircle_forms_a_rectangle(rig):
    """Both lie with their long side along y, so the fingers (along x) close across the arch's 38 mm width."""
    semi = cube(2, 150, 250, kind="semicircle", color="red", yaw=math.pi / 2)
    arch = cube(1, 0, 250, kind="arch", color="orange", yaw=math.pi / 2)
    world, drv, _ = rig(arch, semi)
    pick(drv, 0, 250, arch.top, depth=8.0)
    assert world.held_id == 1
    drv.to(150, 250, 120, steps=20)
    drv.open()
    assert world.get(1).z == pytest.approx(0.0)
    assert world.get(1).top == pytest.approx(38.0)


@pytest.mark.parametrize(("offset", "turn_deg", "seated"), [(6.0, 0.0, True), (-5.0, 8.0, True), (12.0, 0.0, False)])
def test_an_arch_let_down_near_a_semicircle_slides_onto_it_centred(rig, offset, turn_deg, seated):
    """Off centre across the span by up to SEAT_MM and turned by up to SEAT_YAW the arch's legs slide down the
    curve; further off it lands on the semicircle's ridge and topples."""
    semi = cube(2, 150, 250, kind="semicircle", color="red", yaw=math.pi / 2)
    arch = cube(1, 0, 250, kind="arch", color="orange", yaw=math.pi / 2 + math.radians(turn_deg))
    world, drv, _ = rig(arch, semi)
    pick(drv, 0, 250, arch.top, depth=8.0)
    drv.to(150, 250 + offset, 120, steps=20)
    drv.to(150, 250 + offset, 38 - 8 + 3, steps=20)
    drv.open()
    landed = world.get(1)
    assert ("seat" in kinds(world)) is seated
    if seated:
        assert landed.bottom == pytest.approx(0.0) and landed.y == pytest.approx(250.0)
        assert math.sin(landed.yaw - semi.yaw) == pytest.approx(0.0, abs=1e-9)
    else:
        assert landed.bottom > 1.0 or not landed.upright


@pytest.mark.parametrize(("offset", "toppled"), [(0.0, False), (8.0, True)])
def test_a_block_on_a_semicircle_stays_only_on_its_ridge(rig, offset, toppled):
    world, drv, _ = rig(cube(1, 0, 250, size="small"), cube(2, 150, 250, kind="semicircle"))
    pick(drv, 0, 250, 25.0, depth=10.0)
    drv.to(150 + offset, 250, 120, steps=20)
    drv.to(150 + offset, 250, world.get(2).top + 25 - 10 + 1, steps=20)
    drv.open()
    assert ("topple" in kinds(world)) is toppled
    assert world.get(1).bottom == pytest.approx(0.0 if toppled else world.get(2).top)


# --- collisions ------------------------------------------------------------------------------------------------


def test_descending_with_closed_fingers_onto_a_block_is_a_collision_that_pushes_it(rig):
    world, drv, _ = rig(cube(1, 0, 250))
    drv.angle = CLOSED_ANGLE
    drv.to(10, 250, 100)
    drv.to(10, 250, 20, steps=40)
    assert kinds(world).count("collision") == 1
    block = world.get(1)
    assert block.z == 0.0 and math.hypot(block.x, block.y - 250) > 5.0
    assert world.held_id is None


def test_a_finger_landing_on_a_block_pushes_it_aside(rig):
    world, drv, _ = rig(cube(1, 0, 250))
    drv.to(35, 250, 100)
    drv.to(35, 250, 20, steps=40)
    assert kinds(world).count("collision") == 1
    block = world.get(1)
    assert block.z == 0.0 and math.hypot(block.x, block.y - 250) > 5.0


def test_a_collision_with_a_stack_leaves_everything_at_rest(rig):
    world, drv, _ = rig(cube(1, 0, 250), cube(2, 0, 250, z=38.0, color="blue"))
    drv.angle = CLOSED_ANGLE
    drv.to(10, 250, 150)
    drv.to(10, 250, 50, steps=60)
    assert "collision" in kinds(world)
    assert_at_rest(world)


def assert_at_rest(world):
    """Every object lies on the board or on the top of an object below it, and none overlap."""
    objects = world.objects
    for obj in objects:
        below = [o.top for o in objects if o.id != obj.id and overlap_area(o, obj) > 1.0 and o.top <= obj.bottom + 0.5]
        assert obj.bottom == pytest.approx(max(below, default=0.0), abs=0.5), obj
    for a in objects:
        for b in objects:
            if a.id < b.id and min(a.top, b.top) - max(a.bottom, b.bottom) > 0.5:
                assert overlap_area(a, b) < 1.0, (a, b)


def test_a_pedestal_is_hit_but_not_pushed(rig):
    tags, pedestals = elevated_tags({5: (0.0, 300.0, 60.0)})
    world, drv, _ = rig(*pedestals)
    drv.to(0, 300, 150)
    drv.to(0, 300, 40, steps=40)
    assert kinds(world) == ["collision"]
    assert world.get(pedestals[0].id) == pedestals[0]
    assert world.held_id is None


# --- bookkeeping ---------------------------------------------------------------------------------------------


def test_version_counts_changes_only(rig):
    world, drv, _ = rig(cube(1, 0, 250))
    v0 = world.version
    drv.to(0, 250, 150)
    drv.to(0, 250, 140, steps=5)
    assert world.version == v0
    world.move(1, x=5.0)
    assert world.version == v0 + 1
    world.add(cube(2, 100, 250))
    world.remove(2)
    assert world.version == v0 + 3
    assert isinstance(world.objects, tuple)


def test_board_and_tags():
    assert vertical_lines(DEFAULT_BOARD) == tuple(float(x) for x in range(-500, 501, 50))
    assert horizontal_lines(DEFAULT_BOARD) == tuple(float(y) for y in range(-175, 476, 50))
    tags = [(t.id, t.x, t.y) for t in DEFAULT_BOARD.tags]
    assert tags == [(1, -250, -25), (2, 250, -25), (3, 250, 275), (4, -250, 275)]
    assert DEFAULT_BOARD.tags[0].printed_mm == pytest.approx(45.0)
    tags, pedestals = elevated_tags()
    assert [t.id for t in tags] == [5, 6, 7, 8]
    assert all(p.top == pytest.approx(t.z) and (p.x, p.y) == (t.x, t.y) for t, p in zip(tags, pedestals, strict=True))


def test_default_dims_describe_the_shapes():
    assert default_dims("cube", "large") == (38.0, 38.0, 38.0)
    assert default_dims("cube", "small") == (25.0, 25.0, 25.0)
    dx, dy, h = default_dims("cylinder", "small")
    assert dx == dy == 25.0 and h > 38.0
    arch, semi = default_dims("arch"), default_dims("semicircle")
    assert semi[2] == pytest.approx(semi[0] / 2) and arch[2] == 38.0
    with pytest.raises(ValueError, match="unknown object kind"):
        default_dims("sphere")


# --- imperfections ---------------------------------------------------------------------------------------------

WORKSPACE = [
    (x, y, z)
    for x in range(-350, 351, 100)
    for y in range(-75, 401, 100)
    for z in (20, 60, 150)
    if 120 <= math.hypot(x, y) <= 400
]


def tip_errors(imperfections, load=0.0):
    world = World(imperfections=imperfections)
    out = []
    for p in WORKSPACE:
        plan = plan_grasp(*p)
        if plan.ok:
            reach = math.hypot(p[0], p[1])
            error = np.linalg.norm(world.tip_pose(plan.q, load)[:3, 3] - fk_pox(plan.q)[:3, 3])
            out.append((reach, error))
    return np.array(out)


def test_ideal_arm_is_its_encoders():
    world = World(imperfections=ArmImperfections.ideal())
    q = plan_grasp(200, 200, 30).q
    world.step(q, OPEN_ANGLE, 0.0)
    world.step(q + 0.01, OPEN_ANGLE, 0.01)
    assert np.allclose(world.tip_pose(q + 0.01), fk_pox(q + 0.01))


@pytest.mark.parametrize("seed", range(8))
def test_realistic_arm_is_off_by_5_to_20_mm(seed):
    errors = tip_errors(ArmImperfections.realistic(seed))
    assert 5.0 <= errors[:, 1].max() <= 20.0
    assert 3.0 <= errors[:, 1].mean() <= 15.0


def test_sag_grows_with_reach_and_payload():
    sag_only = ArmImperfections(sag_compliance=ArmImperfections.realistic().sag_compliance)
    errors = tip_errors(sag_only)
    near, far = errors[errors[:, 0] < 180, 1], errors[errors[:, 0] > 350, 1]
    assert 1.0 < near.mean() < 6.0 and 9.0 < far.mean() < 16.0
    assert (tip_errors(sag_only, load=60.0)[:, 1] > errors[:, 1]).all()
    world = World(imperfections=sag_only)
    q = plan_grasp(0, 380, 20).q
    assert world.tip_pose(q)[2, 3] < fk_pox(q)[2, 3] - 5.0


def test_backlash_depends_on_the_direction_of_the_last_motion():
    imp = ArmImperfections(backlash=(math.radians(0.25),) * 5)
    world = World(imperfections=imp)
    q = plan_grasp(0, 300, 30).q
    world.step(q - 0.02, OPEN_ANGLE, 0.0)
    world.step(q, OPEN_ANGLE, 0.01)
    from_below = world.true_joints(q)
    world.step(q + 0.02, OPEN_ANGLE, 0.02)
    world.step(q, OPEN_ANGLE, 0.03)
    from_above = world.true_joints(q)
    assert from_above - from_below == pytest.approx(np.full(5, math.radians(0.25)))


# --- pieces of real scenes: other colours, bars, tools, cables, hands --------------------------------------------


def test_pieces_of_other_colours_and_the_new_kinds_are_objects():
    for color in ("cyan", "black", "pink", "white"):
        assert SimObject(1, "cube", color, "large", 0, 250, 0, 0, default_dims("cube")).top == 38.0
    assert COLORS == ("red", "orange", "yellow", "green", "blue", "purple")
    assert default_dims("bar", "small") == (75.0, 25.0, 25.0) and default_dims("bar", "large") == (76.0, 38.0, 38.0)
    assert [SimObject(1, k, "black", "large", 0, 250, 0, 0, default_dims(k)).fixed
            for k in ("bar", "screwdriver", "tape_measure")] == [False, True, True]
    with pytest.raises(ValueError, match="path"):
        SimObject(1, "cable", "black", "large", 0, 250, 0, 0, default_dims("cable"))
    with pytest.raises(ValueError, match="path"):
        SimObject(1, "cube", "red", "large", 0, 250, 0, 0, default_dims("cube"), path=((0, 0, 0), (10, 0, 0)))
    cord = props.cable(1, [(-600, 100, -12), (-550, 100, 0), (-400, 160, 0)])
    assert cord.scenery and cord.fixed
    assert cord.corners[:, 0].min() == pytest.approx(-603.0) and cord.corners[:, 1].max() == pytest.approx(163.0)
    assert cord.bottom == pytest.approx(-12.0) and cord.top == pytest.approx(6.0)


def test_a_bar_and_a_cube_of_another_colour_are_grasped_like_blocks(rig):
    yaw = math.atan2(250, 100) - math.pi / 2
    for obj in (cube(1, 100, 250, yaw=yaw, color="cyan"),
                SimObject(1, "bar", "pink", "small", 100, 250, 0.0, yaw + math.pi / 2, default_dims("bar", "small"))):
        world, drv, gripper = rig(obj)
        pick(drv, 100, 250, obj.top, yaw, depth=10.0)
        assert world.held_id == 1
        assert opening_from_angle(gripper.limit) == pytest.approx(obj.dims[1], abs=0.3)


def test_a_tool_is_hit_but_stays_put(rig):
    tool = props.screwdriver(1, 0.0, 300.0, 0.0, "yellow")
    world, drv, _ = rig(tool)
    drv.angle = CLOSED_ANGLE
    drv.to(-40, 300, 100)
    drv.to(-40, 300, 5, steps=40)
    assert kinds(world) == ["collision"]
    assert world.get(1) == tool and world.held_id is None


def test_cables_and_hands_take_no_part_in_the_physics(rig):
    cord = props.cable(1, [(-600, 250, -12), (-550, 250, 0), (-40, 250, 0), (40, 250, 0)])
    hand = props.hand(2, (150, 250), math.pi, 30.0)
    world, drv, _ = rig(cord, hand, cube(3, 150, 150))
    drv.angle = CLOSED_ANGLE
    for x in (0, 150):
        drv.to(x, 250, 120)
        drv.to(x, 250, 10, steps=40)
    assert world.events == () and world.get(1) == cord and world.get(2) == hand
    drv.open()
    pick(drv, 150, 150, 38.0)
    drv.to(20, 250, 100, steps=20)
    drv.to(20, 250, 50, steps=20)
    drv.open()
    assert world.get(3).z == pytest.approx(0.0), "a block let go over a cable rests on the board"


def test_a_script_brings_a_hand_in_and_takes_it_out_by_world_time():
    world = World(imperfections=ArmImperfections.ideal())
    visit = props.hand_visit(7, world.board, (-150.0, 150.0), 60.0, start=10.0)
    block = cube(1, -150.0, 150.0)
    world.script(7, visit)
    world.add_at(block, visit.arrival + 0.5)
    seen = {}
    for t in (9.0, visit.start + visit.reach_s / 2, visit.arrival, visit.arrival + 1.0, visit.end + 0.1):
        world.step(SLEEP, OPEN_ANGLE, t)
        seen[t] = {o.id: o for o in world.objects}
    before, reaching, over, staying, after = seen.values()
    assert before == {} and set(after) == {1}
    assert set(reaching) == {7} and set(staying) == {1, 7}
    tip = np.array([over[7].x, over[7].y]) + 210.0 * np.array([math.cos(over[7].yaw), math.sin(over[7].yaw)])
    assert tip == pytest.approx((-150.0, 150.0), abs=1e-6) and over[7].bottom == pytest.approx(60.0)
    assert reaching[7].y > over[7].y, "it comes in from the far edge, the nearest to the spot"
    assert staying[1] == block
    world.script(8, lambda now: cube(8, 0.0, 250.0))
    with pytest.raises(ValueError, match="scenery"):
        world.step(SLEEP, OPEN_ANGLE, 30.0)
