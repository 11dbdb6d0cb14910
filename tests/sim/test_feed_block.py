"""The workcell's team member feeding To the sky: a fed block is there at once, or, with the hand option, set
down under a hand that reaches in over the spot, stays and withdraws."""

import pytest

from armlab.hardware.sim.arm_model import ArmImperfections
from armlab.hardware.sim.props import hand_visit
from armlab.hardware.sim.workcell import FEED_HAND_HEIGHT_MM, FEED_HAND_ID, Workcell
from armlab.kinematics.geometry import SLEEP
from armlab.kinematics.gripper import OPEN_ANGLE

SPOT = (150.0, 150.0)


@pytest.fixture
def workcell():
    cell = Workcell(imperfections=ArmImperfections.ideal())
    yield cell
    cell.stop()


def test_without_the_hand_the_block_is_there_at_once(workcell):
    workcell.feed_block(SPOT)
    (block,) = workcell.world.objects
    assert (block.kind, block.size, block.x, block.y, block.z) == ("cube", "large", *SPOT, 0.0)


def test_with_the_hand_the_block_appears_under_it_while_it_stays(workcell):
    world = workcell.world
    start = workcell.clock.now()
    workcell.feed_block(SPOT, hand=True)
    assert world.objects == ()
    visit = hand_visit(FEED_HAND_ID, world.board, SPOT, FEED_HAND_HEIGHT_MM, start)
    seen, hands = [], []
    for t in (start + visit.reach_s / 2, visit.arrival + 0.1, visit.arrival + visit.stay_s * 0.75, visit.end + 0.1):
        world.step(SLEEP, OPEN_ANGLE, t)
        seen.append({o.kind for o in world.objects})
        hands += [o for o in world.objects if o.kind == "hand"]
    assert seen == [{"hand"}, {"hand"}, {"hand", "cube"}, {"cube"}]
    block = next(o for o in world.objects if o.kind == "cube")
    assert (block.x, block.y) == SPOT and world.events == ()
    assert hands[1] == visit(visit.arrival + 0.1) and hands[1].bottom == FEED_HAND_HEIGHT_MM


def test_each_fed_block_gets_a_new_id(workcell):
    workcell.feed_block(SPOT)
    workcell.feed_block((-150.0, 150.0))
    assert sorted(o.id for o in workcell.world.objects) == [1, 2]
