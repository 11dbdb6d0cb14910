"""To the sky's pile carried onto the tower: the split between tower and pile from the IK, where the pile may
stand, and how the camera's view after a carry is read (world frame, mm). The carry itself, on the simulated
workcell with the realistic arm and camera, is in tests/tasks/test_events.py; the pile's physics in
tests/sim/test_pile_physics.py."""

import math

from armlab.board import DEFAULT_BOARD
from armlab.kinematics.ik import solve_ik
from armlab.planning.scene import Scene
from armlab.tasks import sky_pile
from armlab.tasks.tower import TOWER_SPOT, tower_limit
from armlab.vision.blocks import Block, Detections

EDGE = sky_pile.EDGE


def block(x, y, level=1, color="red"):
    return Block(color, "large", x, y, level * EDGE, 0.0, level - 1, 1.0, EDGE)


def scene_of(*blocks):
    scene = Scene()
    scene.update(Detections(tuple(blocks)))
    return scene


def test_the_split_makes_the_goal_with_a_tower_the_level_grip_reaches_and_a_pile_far_round():
    split = sky_pile.split_for(Scene(), TOWER_SPOT, DEFAULT_BOARD, tower_limit)
    assert split.tower + split.pile == sky_pile.GOAL_BLOCKS > tower_limit()
    assert split.tower < tower_limit() and split.pile <= tower_limit(*split.pile_spot)
    turn = abs(math.atan2(split.pile_spot[1], split.pile_spot[0]) - math.atan2(TOWER_SPOT[1], TOWER_SPOT[0]))
    assert turn >= sky_pile.SEPARATION
    assert math.isclose(math.hypot(*split.pile_spot), sky_pile.PILE_REACH_MM)
    # one block more on the tower and the pile's base could no longer be set on it level
    over = (split.tower + 1) * EDGE + EDGE / 2 + sky_pile.GRIP_ABOVE_MM + sky_pile.ABOVE_TOWER_MM
    assert not solve_ik((*TOWER_SPOT, over), 0.0, 0.0).ok


def test_the_pile_goes_where_fewest_blocks_lie_and_the_tower_takes_those_first():
    first = sky_pile.split_for(Scene(), TOWER_SPOT, DEFAULT_BOARD, tower_limit)
    in_the_way = scene_of(block(first.pile_spot[0] + 30.0, first.pile_spot[1] + 40.0))
    other = sky_pile.split_for(in_the_way, TOWER_SPOT, DEFAULT_BOARD, tower_limit)
    assert math.dist(other.pile_spot, first.pile_spot) > sky_pile.PILE_CLEARANCE_MM
    assert not sky_pile.near_pile(in_the_way, other.pile_spot)
    reach = sky_pile.PILE_REACH_MM
    spots = [(reach * math.cos(a), reach * math.sin(a)) for a in sky_pile.PILE_HEADINGS]
    everywhere = scene_of(*(block(x, y) for x, y in spots))
    crowded = sky_pile.split_for(everywhere, TOWER_SPOT, DEFAULT_BOARD, tower_limit)
    fewest = min(len(sky_pile.near_pile(everywhere, spot)) for spot in spots)
    assert fewest > 0 and len(sky_pile.near_pile(everywhere, crowded.pile_spot)) == fewest


def test_a_level_carry_learns_where_it_landed_only_from_a_block_on_top_of_the_tower():
    sent = (1.0, 201.0)
    on_top = scene_of(block(4.0, 208.0, level=12))
    assert sky_pile.landed(on_top, sent, 11) == sky_pile.LevelOffset(3.0, 7.0)
    assert sky_pile.landed(on_top, sent, 12) is None  # it is not one higher than the tower was
    assert sky_pile.landed(scene_of(block(1.0, 260.0, level=1)), sent, 11) is None


def test_a_pile_arrived_when_its_spot_is_bare_and_the_tower_stands_as_high_or_nothing_fell():
    pile, tower = (-350.0, 0.0), (0.0, 200.0)
    before = sky_pile.count_around(scene_of(block(*tower, level=12)), (tower, pile))

    def arrived(*seen):
        return sky_pile.pile_arrived(scene_of(*seen), pile, tower, 12, 10, before)

    assert arrived(block(*tower, level=22))
    assert arrived(block(*tower, level=12))  # the camera cannot measure the top: nothing new round the tower
    assert not arrived(block(*tower, level=12), block(60.0, 260.0))  # a block fell beside it
    assert not arrived(block(*tower, level=12), block(*pile, level=10))  # the pile is still where it was
    assert arrived()  # the tower's top too near the lens for the camera, and nothing lying round


def test_the_lean_of_a_held_pile_is_read_from_where_its_top_moved_along_the_reach():
    base, top_before = (-303.0, 175.0), (-301.0, 176.0)  # it stood leaning 2 mm before the lift
    heading = math.atan2(base[1], base[0])
    out = 14.0  # its top now 14 mm further out along the reach, 400 mm over the grip
    seen = Detections((block(top_before[0] + out * math.cos(heading), top_before[1] + out * math.sin(heading),
                             level=11),))
    assert math.isclose(sky_pile.pile_tilt(seen, base, top_before, 400.0), math.atan2(out, 400.0))
    sideways = Detections((block(top_before[0] - 10.0 * math.sin(heading), top_before[1] + 10.0 * math.cos(heading),
                                 level=11),))
    assert abs(sky_pile.pile_tilt(sideways, base, top_before, 400.0)) < 1e-9
    assert sky_pile.pile_tilt(Detections(), base, top_before, 400.0) is None
