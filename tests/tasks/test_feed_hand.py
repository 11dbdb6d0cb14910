"""To the sky's simulated team member: a fed block is there at once, or, with the hand option, set down under a
hand that reaches in over the feed spot, stays and withdraws."""

from types import SimpleNamespace

from armlab.hardware.sim.props import hand_visit
from armlab.hardware.sim.world import ArmImperfections, World
from armlab.kinematics.geometry import SLEEP
from armlab.kinematics.gripper import OPEN_ANGLE
from armlab.tasks.events import FEED_HAND_HEIGHT_MM, FEED_HAND_ID, FEED_SPOTS, _feed


def feeding(now: float):
    world = World(imperfections=ArmImperfections.ideal())
    station = SimpleNamespace(workcell=SimpleNamespace(world=world), clock=SimpleNamespace(now=lambda: now))
    planner = SimpleNamespace(free_spot=lambda size, spots: spots[1])
    return world, station, planner


def test_without_the_hand_the_block_is_there_at_once():
    world, station, planner = feeding(5.0)
    assert _feed(station, planner)
    (block,) = world.objects
    assert (block.kind, block.size, block.x, block.y, block.z) == ("cube", "large", *FEED_SPOTS[1], 0.0)


def test_with_the_hand_the_block_appears_under_it_while_it_stays():
    world, station, planner = feeding(5.0)
    assert _feed(station, planner, hand=True)
    assert world.objects == ()
    visit = hand_visit(FEED_HAND_ID, world.board, FEED_SPOTS[1], FEED_HAND_HEIGHT_MM, 5.0)
    seen, hands = [], []
    for t in (5.0 + visit.reach_s / 2, visit.arrival + 0.1, visit.arrival + visit.stay_s * 0.75, visit.end + 0.1):
        world.step(SLEEP, OPEN_ANGLE, t)
        seen.append({o.kind for o in world.objects})
        hands += [o for o in world.objects if o.kind == "hand"]
    assert seen == [{"hand"}, {"hand"}, {"hand", "cube"}, {"cube"}]
    block = next(o for o in world.objects if o.kind == "cube")
    assert (block.x, block.y) == FEED_SPOTS[1] and world.events == ()
    assert hands[1] == visit(visit.arrival + 0.1) and hands[1].bottom == FEED_HAND_HEIGHT_MM
