"""An event run's record: the score of the blocks the camera sees against the world's truth, and how a run
ended in words."""

import pytest

from armlab.board import DEFAULT_BOARD
from armlab.hardware.sim.frames import simulated_frame
from armlab.hardware.sim.scenes import checkpoint_stacks
from armlab.planning.approach import LOOK
from armlab.station.perception import Perception
from armlab.station.statemachine import Outcome
from armlab.tasks.event_record import camera_score, ending, seen_pieces
from armlab.tasks.events import score
from armlab.vision.calibration import calibrate


class StillCamera:
    """A camera whose latest frame is always ``frame``."""

    def __init__(self, frame):
        self.frame = frame

    def latest(self):
        return self.frame


@pytest.fixture(scope="module")
def stacks_seen():
    """Four rainbow stacks of three large blocks, their frame (arm at the look pose) and a calibration."""
    objects = checkpoint_stacks((3,))[3]
    frame, _ = simulated_frame(objects, joints=LOOK)
    empty, _ = simulated_frame(joints=LOOK)
    return objects, frame, calibrate(empty)


@pytest.mark.parametrize(("name", "level"), [("stack_em_high", 1), ("pick_n_sort", 1), ("pick_n_stack", 2)])
def test_the_camera_scores_the_blocks_it_sees_as_the_truth_scores_them(stacks_seen, tmp_path, name, level):
    objects, frame, calibration = stacks_seen
    perception = Perception(lambda: calibration, tmp_path / "colors.json", DEFAULT_BOARD)
    pieces = seen_pieces(perception.detect(frame))
    assert len(pieces) == len(objects)
    truth = score(name, level, objects, 50.0)
    assert score(name, level, pieces, 50.0) == truth
    board = camera_score(StillCamera(frame), perception, name, level)
    assert board.measure(50.0) == truth and board.label == "Score as the camera sees it"


def test_without_a_calibration_the_camera_score_says_why(stacks_seen, tmp_path):
    _, frame, _ = stacks_seen
    measured = camera_score(StillCamera(frame), Perception(lambda: None, tmp_path / "colors.json"), "pick_n_sort",
                            1).measure(1.0)
    assert (measured.points, measured.max_points) == (0, 0)
    assert measured.details[0].startswith("not scored: block detection needs a camera calibration")


def test_how_a_run_ended_in_words():
    assert ending(Outcome("pick_n_sort", "3 of 14 slots filled"), 20.0, 180.0) == "finished"
    assert ending(Outcome("pick_n_sort", "Pick 'n sort! failed: out of reach", RuntimeError()), 20.0,
                  180.0) == "Pick 'n sort! failed: out of reach"
    assert ending(Outcome("pick_n_sort", "pick_n_sort abandoned after 270 s", stopped=True), 270.0,
                  180.0) == "timed out after 180 s"
    assert ending(Outcome("pick_n_sort", "3 of 14 slots filled"), 181.0, 180.0) == "timed out after 180 s"
    assert ending(Outcome("line_em_up", "abandoned for Sleep", stopped=True), 30.0,
                  600.0) == "stopped: abandoned for Sleep"
