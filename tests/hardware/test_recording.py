"""How big recordings are, how ``max_fps`` thins them out, and how a recording stops when its disk runs low:
real pyrealsense2 recordings of real frames, read back through ``RealSensePlayback``."""

import shutil

import numpy as np
import pytest
from test_realsense import make_frames, read_all

from armlab.hardware.realsense import RealSensePlayback
from armlab.hardware.recording import FrameRecorder, LowDiskSpaceError, record_session, size_text
from armlab.hardware.sim.camera import SimCamera
from armlab.hardware.sim.scenes import make_scene
from armlab.hardware.sim.workcell import Workcell
from armlab.sim_clock import SimClock

MAX_BYTES_PER_FRAME = 1_750_000
"""A recorded 1280×720 frame of the simulated camera, noise and all: 1.65 MB measured (LZ4), with 6 % to spare."""


def test_simulated_camera_frames_play_back_exactly_within_the_size_per_frame(tmp_path):
    clock = SimClock()
    workcell = Workcell(clock=clock, scene=make_scene("pick_n_sort", 1, 0), seed=0).start()
    try:
        with SimCamera(workcell, seed=0) as camera:
            frames = [camera.read(timeout=2.0) for _ in range(6)]
    finally:
        workcell.stop()
        clock.close()
    path = record_session(frames, tmp_path / "sim.db3")
    with RealSensePlayback(path) as playback:
        played = read_all(playback)
    assert [f.frame_number for f in played] == [f.frame_number for f in frames]
    for original, back in zip(frames, played, strict=True):
        assert np.array_equal(back.depth, original.depth)
        assert np.array_equal(back.color, original.color)  # bgr8: colour is kept exactly too
    assert path.stat().st_size <= MAX_BYTES_PER_FRAME * len(frames)


def test_max_fps_keeps_the_first_frame_of_each_period(tmp_path):
    frames = make_frames(n=60, width=64, height=48, first=0)  # 2 s at 30 fps, timestamps from 12 s
    with FrameRecorder(tmp_path / "thin.db3", max_fps=2.0) as recorder:
        kept = [frame.frame_number for frame in frames if recorder.write(frame)]
    assert recorder.fps == 2
    expected = [0, 15, 30, 45]  # timestamps 12.0, 12.5, 13.0, 13.5 s
    assert kept == expected and recorder.frames_written == 4
    with RealSensePlayback(tmp_path / "thin.db3") as playback:
        played = read_all(playback)
    assert [f.frame_number for f in played] == expected
    assert all(np.array_equal(back.depth, frames[back.frame_number].depth) for back in played)


def test_progress_gives_the_size_so_far_and_the_free_space(tmp_path):
    recorder = FrameRecorder(tmp_path / "grow.db3")
    assert recorder.progress().size_bytes == 0 and recorder.progress().frames == 0
    with recorder:
        for frame in make_frames(n=3, width=64, height=48):
            recorder.write(frame)
        progress = recorder.progress()
    assert progress.frames == 3 and progress.size_bytes > 0
    assert 0 < progress.free_bytes <= shutil.disk_usage(tmp_path).total


def test_a_disk_below_the_margin_stops_the_recording_and_keeps_what_was_written(tmp_path):
    frames = make_frames(n=5, width=64, height=48)
    recorder = FrameRecorder(tmp_path / "full.db3", min_free_bytes=0)
    for frame in frames[:3]:
        recorder.write(frame)
    recorder.min_free_bytes = shutil.disk_usage(tmp_path).total + 1  # no disk has that much free: it is "full"
    with pytest.raises(LowDiskSpaceError, match=r"free on the disk of .*less than the .* a recording leaves"):
        recorder.write(frames[3])
    assert recorder.close() == tmp_path / "full.db3"
    with RealSensePlayback(tmp_path / "full.db3") as playback:
        played = read_all(playback)
    assert [f.frame_number for f in played] == [f.frame_number for f in frames[:4]]
    assert all(np.array_equal(a.depth, b.depth) for a, b in zip(frames, played, strict=False))


@pytest.mark.parametrize(("n_bytes", "text"), [(820_000, "820 kB"), (96_300_000, "96.3 MB"),
                                               (41_234_000_000, "41.2 GB")])
def test_size_text(n_bytes, text):
    assert size_text(n_bytes) == text
