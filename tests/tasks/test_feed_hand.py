"""To the sky's next block: in simulation the workcell sets it down on the first free feed spot; on a station
without a simulated workcell the user is asked to set it there."""

from types import SimpleNamespace

from armlab.hardware.sim.workcell import Workcell
from armlab.hardware.sim.world import ArmImperfections
from armlab.tasks.events import FEED_SPOTS, _feed


def _planner():
    """A planner whose first free feed spot is the second."""
    return SimpleNamespace(free_spot=lambda size, spots: spots[1])


def test_in_simulation_the_workcell_sets_the_block_on_the_free_spot():
    workcell = Workcell(imperfections=ArmImperfections.ideal())
    try:
        _feed(SimpleNamespace(workcell=workcell), _planner())
        (block,) = workcell.world.objects
        assert (block.kind, block.size, block.x, block.y) == ("cube", "large", *FEED_SPOTS[1])
    finally:
        workcell.stop()


def test_without_a_simulated_workcell_the_user_is_asked_to_place_it():
    said = []
    _feed(SimpleNamespace(workcell=None, machine=SimpleNamespace(say=said.append)), _planner())
    assert said == ["To the sky: set a large block down at x = 150, y = 150 mm"]
