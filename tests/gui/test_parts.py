"""The window's parts that need no screen: readout text, pixel mapping, views, command bookkeeping."""

import dataclasses
from concurrent.futures import Future

import numpy as np
import pytest

from armlab.errors import BadFileError
from armlab.gui import readouts
from armlab.gui.commands import DirectControl, Watch
from armlab.gui.video_view import fit_rect, image_to_widget, widget_to_image
from armlab.gui.views import VIEWS, BirdseyeWarp, Overlays, colorize_depth, render_view
from armlab.hardware.sim.frames import simulated_frame
from armlab.station.arm_control import Command
from armlab.vision.calibration import calibrate


@pytest.fixture(scope="module")
def scene():
    frame, truth = simulated_frame(noise=False)
    return frame, truth, calibrate(frame)


def test_the_image_is_letterboxed_and_pixels_map_both_ways():
    rect = fit_rect(1280, 720, 1000, 1000)
    assert rect == pytest.approx((0.0, 218.75, 1000.0, 562.5))
    assert widget_to_image(500, 100, rect, 1280, 720) is None
    u, v = widget_to_image(*image_to_widget(100.0, 700.0, rect, 1280, 720), rect, 1280, 720)
    assert (u, v) == pytest.approx((100.0, 700.0))


def test_readouts_show_dashes_without_a_state():
    assert readouts.joint_texts(None) == ["—"] * 5
    assert readouts.pose_texts(None) == ["—"] * 6
    assert readouts.gripper_text(None) == "—"


def test_the_tip_pose_at_home_is_in_front_of_the_arm():
    x, y, z, *_ = readouts.tip_pose(np.zeros(5))
    assert abs(x) < 1e-6 and y > 300 and z > 200


def test_hover_reading_through_the_calibration_and_the_birdseye_view(scene):
    frame, _, cal = scene
    board_point = np.array([-150.0, 100.0, 0.0])
    pixel = cal.world_to_pixel([board_point])[0]
    reading = readouts.hover_reading("Video", pixel, frame, cal)
    assert np.linalg.norm(np.array(reading.world) - board_point) < 3.0
    assert reading.world_text.endswith(") mm")
    view = cal.birdseye.world_to_view @ np.array([*board_point[:2], 1.0])
    through = readouts.hover_reading("Bird's-eye", view[:2] / view[2], frame, cal)
    assert np.linalg.norm(np.array(through.world) - board_point) < 3.0
    uncalibrated = readouts.hover_reading("Video", pixel, frame, None)
    assert uncalibrated.world_text == "(—, —, —)" and "mm" in uncalibrated.pixel_text
    assert readouts.hover_reading("Bird's-eye", (5, 5), frame, None) is None
    assert readouts.hover_reading("Video", (-3, 5), frame, cal) is None


def test_no_depth_reads_as_a_dash(scene):
    frame, _, cal = scene
    import dataclasses

    blind = dataclasses.replace(frame, depth=np.zeros_like(frame.depth))
    reading = readouts.hover_reading("Video", (640, 360), blind, cal)
    assert reading.pixel_text == "(640, 360, —)" and reading.world_text == "(—, —, —)"


def test_every_view_renders_a_full_size_colour_image(scene):
    frame, _, cal = scene
    warp = BirdseyeWarp()
    for view in VIEWS:
        image = render_view(view, frame, cal, Overlays(), warp)
        assert image.shape == (720, 1280, 3) and image.dtype == np.uint8
    uncalibrated = render_view("Grid", frame, None, Overlays(), warp)
    assert not np.array_equal(uncalibrated, frame.color), "the view says it needs a calibration"
    with pytest.raises(ValueError, match="unknown view"):
        render_view("X-ray", frame, cal, Overlays(), warp)


def test_depth_colours_black_where_there_is_no_depth():
    depth = np.full((20, 30), 900, np.uint16)
    depth[:, :10] = 700
    depth[0, 0] = 0
    image = colorize_depth(depth)
    assert image[0, 0].tolist() == [0, 0, 0]
    assert image[5, 5].tolist() != image[5, 25].tolist()


def test_watch_reports_finished_commands_and_jobs():
    watch = Watch()
    ok, bad = Command("a", lambda: None), Command("b", lambda: None)
    job = Future()
    watch.add("Torque off", ok, lambda _: "torque is off")
    watch.add("Torque on", bad, lambda _: "never")
    watch.add("Saving", job, lambda path: f"saved to {path}")
    assert watch.poll() == [] and watch.pending == 3
    ok._finish()
    bad._finish(error="servo 4 did not answer")
    job.set_exception(BadFileError("disk full"))
    assert watch.poll() == ["torque is off", "Torque on failed: servo 4 did not answer", "Saving failed: disk full"]
    assert watch.pending == 0


def test_watch_waits_for_what_a_command_set_going_to_settle():
    watch = Watch()
    command, stopped = Command("close gripper", lambda: None), []
    watch.add("Closing the gripper", command, lambda _: "Gripper closed", settled=lambda: bool(stopped))
    command._finish()
    assert watch.poll() == [] and watch.pending == 1, "done, but the fingers still move"
    stopped.append(True)
    assert watch.poll() == ["Gripper closed"] and watch.pending == 0
    failed = Command("open gripper", lambda: None)
    watch.add("Opening the gripper", failed, lambda _: "never", settled=lambda: False)
    failed._finish(error="e-stop")
    assert watch.poll() == ["Opening the gripper failed: e-stop"]
    assert readouts.gripper_done_text("holding") == "Gripper closed: holding a block"


def test_the_summary_says_when_the_arm_hides_part_of_the_board(scene):
    from armlab.board import DEFAULT_BOARD
    from armlab.kinematics.geometry import HOME
    from armlab.vision.blocks import Detections

    frame, _, cal = scene
    asleep = readouts.arm_hidden_share(frame, cal, DEFAULT_BOARD, 5.0)
    at_home, _ = simulated_frame(joints=HOME, noise=False)
    home = readouts.arm_hidden_share(at_home, cal, DEFAULT_BOARD, 5.0)
    assert asleep < readouts.HIDDEN_NOTE_SHARE < home < 0.2
    assert readouts.arm_hidden_share(dataclasses.replace(frame, joints=None), cal, DEFAULT_BOARD, 5.0) == 0.0
    assert "hides" not in readouts.blocks_summary(Detections(), asleep)
    assert readouts.blocks_summary(Detections(), home).startswith("No blocks found. The arm hides part of the board")


class _FakeControl:
    def __init__(self):
        self.sent = []

    def move(self, q, moving_time, accel_time):
        command = Command("move", lambda: None)
        self.sent.append((q, moving_time, accel_time, command))
        return command


def test_direct_control_sends_only_the_newest_slider_target():
    control = _FakeControl()
    direct = DirectControl(control)
    direct.request([0.1] * 5, 1.0, 2.0)
    direct.request([0.2] * 5, 1.0, 0.2)
    direct.request([0.3] * 5, 1.0, 0.2)
    assert len(control.sent) == 1 and control.sent[0][2] == 0.5, "accel is capped at half the moving time"
    control.sent[0][3]._finish(error="shoulder outside its limits")
    assert "refused" in direct.poll()
    assert len(control.sent) == 2 and control.sent[1][0][0] == 0.3


def test_the_detection_thread_says_what_block_detection_needs(scene, tmp_path):
    from armlab.gui.detection import DetectionLoop
    from armlab.station.perception import COLORS_FILE, Perception

    frame, _, cal = scene
    perception = Perception(lambda: None, tmp_path / COLORS_FILE)
    loop = DetectionLoop(camera=None, perception=perception)
    loop.want_blocks = loop.want_tags = True
    found = loop.detect_now(frame)
    assert found.blocks is None and "calibrate first" in found.error
    assert sorted(t.id for t in found.tags) == [1, 2, 3, 4] and found.tags_frame == frame.frame_number
    perception.calibration = lambda: cal
    found = loop.detect_now(frame)
    assert found.blocks is not None and found.error == "" and found.colors is perception.colors
    assert found.blocks is perception.latest().detections and found.blocks_frame == frame.frame_number


def test_the_birdseye_maps_match_the_exact_homography_and_lens_model(scene):
    frame, _, cal = scene
    map_x, map_y = BirdseyeWarp().maps(cal)
    assert map_x.shape == (720, 1280)
    rng = np.random.default_rng(0)
    pixels = np.column_stack([rng.integers(0, 1280, 300), rng.integers(0, 720, 300)])
    exact = cal.birdseye_to_pixel(pixels)
    interpolated = np.column_stack([map_x[pixels[:, 1], pixels[:, 0]], map_y[pixels[:, 1], pixels[:, 0]]])
    assert np.max(np.abs(interpolated - exact)) < 0.1
