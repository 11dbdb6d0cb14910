"""To the sky's next block: in simulation the workcell sets it down on the first free feed spot (clear of the
columns being built, and not behind a tall one); on a station without a simulated workcell the user is asked to
set it there."""

from types import SimpleNamespace

from armlab.hardware.sim.arm_model import ArmImperfections
from armlab.hardware.sim.workcell import Workcell
from armlab.planning.scene import Scene
from armlab.station.routines import Say
from armlab.tasks.tower import FEED_SPOTS, _feed
from armlab.vision.blocks import Block, Detections


def _scene() -> Scene:
    """A scene whose first free feed spot is the second: a block stands on the first."""
    scene = Scene()
    scene.update(Detections((Block("red", "large", *FEED_SPOTS[0], 38.0, 0.0, 0, 0.9, 38.0),)))
    return scene


def test_in_simulation_the_workcell_sets_the_block_on_the_free_spot():
    workcell = Workcell(imperfections=ArmImperfections.ideal())
    try:
        assert list(_feed(SimpleNamespace(workcell=workcell), _scene(), [])) == []
        (block,) = workcell.world.objects
        assert (block.kind, block.size, block.x, block.y) == ("cube", "large", *FEED_SPOTS[1])
    finally:
        workcell.stop()


def test_without_a_simulated_workcell_the_user_is_asked_to_place_it():
    said = list(_feed(SimpleNamespace(workcell=None), _scene(), []))
    assert said == [Say("To the sky: set a large block down at x = 150, y = 150 mm")]


def test_no_block_is_asked_for_beside_a_column_or_behind_a_tall_one():
    tower = (-150.0, 150.0)
    scene = Scene()
    scene.update(Detections((Block("red", "large", *tower, 6 * 38.0, 0.0, 5, 0.9, 38.0),
                             Block("red", "large", *FEED_SPOTS[1], 38.0, 0.0, 0, 0.9, 38.0))))
    said = list(_feed(SimpleNamespace(workcell=None), scene, [(*tower, 100.0)]))
    assert FEED_SPOTS[2] == (-200.0, 250.0)  # free, but right behind the tower seen from the arm
    assert said == [Say("To the sky: set a large block down at x = 200, y = 250 mm")]
