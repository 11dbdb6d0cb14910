"""Recording a camera session from the window: the rate choice, the size and free-space text while it records,
and the stop when the disk runs low (the simulated workcell's camera, real pyrealsense2 files)."""

import re
import shutil

from gui_helpers import press, wait_status

from armlab.hardware.realsense import EndOfRecording, RealSensePlayback
from armlab.hardware.recording import DEFAULT_MAX_FPS

PROGRESS = re.compile(r"Recording: (\d+) frames, [\d.]+ [kMG]B; [\d.]+ [kMG]B free")


def frames_in(path) -> list[int]:
    numbers = []
    with RealSensePlayback(path) as playback:
        try:
            while True:
                numbers.append(playback.read(timeout=2.0).frame_number)
        except EndOfRecording:
            return numbers


def test_the_recording_shows_its_size_and_the_free_space_while_it_grows(qtbot, window):
    assert window.recording_rate.currentData() == DEFAULT_MAX_FPS
    window.recording_rate.setCurrentIndex(window.recording_rate.findData(None))  # every frame
    press(qtbot, window, "Record camera session")
    assert not window.recording_rate.isEnabled()
    seen = []

    def counted():
        found = PROGRESS.fullmatch(window.recording_label.text())
        if found and (not seen or int(found[1]) > seen[-1]):
            seen.append(int(found[1]))
        return len(seen) >= 2

    qtbot.waitUntil(counted, timeout=30000)  # refreshed about once a second, however slow the computer
    assert window.recording_label.isVisible()
    window.worker.recording_progress.emit(str(window.station.data_dir / "earlier.db3"), "")  # news of an older one
    qtbot.wait(50)
    assert window.buttons["Record camera session"].isChecked() and window.recording_label.isVisible()
    window.grab().save(str(window.station.data_dir / "window-recording.png"))
    press(qtbot, window, "Record camera session")
    status = wait_status(qtbot, window, "Camera session saved")
    assert window.recording_label.text() == "" and not window.recording_label.isVisible()
    assert window.recording_rate.isEnabled()
    (path,) = (window.station.data_dir / "recordings").glob("*.db3")
    kept = int(status.split("(")[-1].split()[0])
    assert str(path) in status and kept >= seen[-1] and len(frames_in(path)) == kept


def test_a_disk_below_the_margin_stops_the_recording_with_a_message(qtbot, window):
    press(qtbot, window, "Record camera session")
    wait_status(qtbot, window, "Recording the camera session")
    qtbot.waitUntil(lambda: window.worker.recording and window.worker._recorder.frames_written >= 4, timeout=30000)
    # The disk fills up: from now on it has less free space than the recorder's margin.
    window.worker._recorder.min_free_bytes = shutil.disk_usage(window.station.data_dir).total + 1
    status = wait_status(qtbot, window, "Camera session saved")
    assert re.search(r"^Recording stopped: only [\d.]+ [kMG]B free on the disk of .*; free some space", status)
    assert not window.buttons["Record camera session"].isChecked()
    assert window.recording_label.text() == "" and window.recording_rate.isEnabled()
    (path,) = (window.station.data_dir / "recordings").glob("*.db3")
    kept = int(status.split("(")[-1].split()[0])
    assert kept >= 4 and len(frames_in(path)) == kept
