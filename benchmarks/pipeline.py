"""Station video pipeline benchmark at 1280×720 on the simulated workcell's arm, with block detection on.

1. Per-frame cost, stage by stage, run serially on pre-rendered frames of a Pick 'n sort scene with the arm
   moving: grab (read from a 30 fps camera), AprilTags, blocks, overlay (Blocks view), QImage — median and
   95th percentile ms.
2. The station window live for ``--seconds`` (default 60) at 30 fps, Blocks view and block detection on, the
   mouse over the board: frames dropped (published but never shown), frame-to-screen latency (camera publish
   → paint of that frame), the longest time the GUI thread was busy (longest gap between 1 ms timer ticks),
   how many frames the hover readout lags the image, and the detection rates.

Targets: no frame dropped, GUI thread never busy > 20 ms, hover readout ≤ 1 frame behind; exits 1 if missed.

usage: QT_QPA_PLATFORM=offscreen python benchmarks/pipeline.py [--seconds S] [--frames N]
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import threading
import time
from dataclasses import replace

import numpy as np

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

from PyQt6.QtCore import QEvent, QObject, QPoint, Qt, QTimer  # noqa: E402
from PyQt6.QtTest import QTest  # noqa: E402
from PyQt6.QtWidgets import QApplication  # noqa: E402

from armlab.board import DEFAULT_BOARD  # noqa: E402
from armlab.gui.frame_worker import to_qimage  # noqa: E402
from armlab.gui.main_window import MainWindow  # noqa: E402
from armlab.gui.views import BirdseyeWarp, Overlays, render_view  # noqa: E402
from armlab.hardware.camera import Camera, Frame  # noqa: E402
from armlab.hardware.sim.render import Renderer, lab_camera  # noqa: E402
from armlab.hardware.sim.scenes import make_scene  # noqa: E402
from armlab.hardware.sim.world import World  # noqa: E402
from armlab.station.station import build_simulated_station  # noqa: E402
from armlab.vision.apriltags import TagDetector  # noqa: E402
from armlab.vision.blocks import detect_blocks  # noqa: E402
from armlab.vision.calibration import calibrate  # noqa: E402

FPS = 30.0
MAX_GUI_BUSY_MS = 20.0
MAX_HOVER_LAG_FRAMES = 1


def arm_frames(n: int) -> list[Frame]:
    """``n`` frames of a Pick 'n sort scene, the arm sweeping slowly above the board (rad)."""
    world = World(objects=make_scene("pick_n_sort", 1, 0), tags=DEFAULT_BOARD.tags)
    renderer = Renderer(lab_camera(), noise=True, seed=0)
    frames = []
    for i in range(n):
        a = 2 * math.pi * i / n
        q = np.array([0.5 * math.sin(a), -1.2 + 0.2 * math.sin(a), 1.2, 0.9, 0.0])
        r = renderer.render(world, q, 40.0)
        frames.append(Frame(r.color, r.depth, r.K, r.distortion, joints=q, gripper_mm=40.0))
    return frames


class ReplayCamera(Camera):
    """Publishes the given frames in a loop at ``fps`` real frames per second (frame numbers keep rising);
    ``published[n]`` is when frame n was published (time.perf_counter s)."""

    name = "replay camera"

    def __init__(self, frames: list[Frame], fps: float = FPS):
        self.frames, self.period = frames, 1.0 / fps
        self.published: dict[int, float] = {}
        self._latest: Frame | None = None
        self._returned = -1
        self._cond = threading.Condition()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()

    def latest(self) -> Frame | None:
        return self._latest

    def read(self, timeout: float = 1.0) -> Frame:
        with self._cond:
            self._cond.wait_for(lambda: self._latest is not None and self._latest.frame_number != self._returned,
                                timeout)
            self._returned = self._latest.frame_number
            return self._latest

    def _run(self) -> None:
        due, number = time.perf_counter(), 0
        while not self._stop.is_set():
            delay = due - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            frame = replace(self.frames[number % len(self.frames)], frame_number=number, timestamp=number * self.period)
            with self._cond:
                self._latest = frame
                self.published[number] = time.perf_counter()
                self._cond.notify_all()
            number += 1
            due += self.period


def stats(values) -> tuple[float, float]:
    values = np.asarray(values, float)
    return float(np.median(values)), float(np.percentile(values, 95))


def stage_costs(frames: list[Frame], cal) -> dict[str, list[float]]:
    """Serial per-frame cost of each stage (ms), with the grab from a live 30 fps replay."""
    camera = ReplayCamera(frames)
    camera.start()
    detector, warp = TagDetector(), BirdseyeWarp()
    costs: dict[str, list[float]] = {k: [] for k in ("grab", "tags", "blocks", "overlay", "qimage", "total")}
    for _ in range(len(frames)):
        t0 = time.perf_counter()
        frame = camera.read()
        grabbed = time.perf_counter()
        tags = detector.detect(frame.color)
        t2 = time.perf_counter()
        blocks = detect_blocks(frame, cal)
        t3 = time.perf_counter()
        image = render_view("Blocks", frame, cal, Overlays(tuple(tags), 0, blocks, 0), warp)
        t4 = time.perf_counter()
        to_qimage(image)
        t5 = time.perf_counter()
        waited = grabbed - max(t0, camera.published[frame.frame_number])
        for key, value in zip(costs, (waited, t2 - grabbed, t3 - t2, t4 - t3, t5 - t4, waited + t5 - grabbed),
                              strict=True):
            costs[key].append(value * 1000.0)
    camera.stop()
    return costs


class PaintClock(QObject):
    """Records, at each paint of the video, which frame is on screen and when."""

    def __init__(self, window: MainWindow):
        super().__init__()
        self.window, self.painted = window, {}
        window.video.installEventFilter(self)

    def eventFilter(self, watched, event) -> bool:
        if event.type() == QEvent.Type.Paint and self.window.result is not None:
            self.painted.setdefault(self.window.result.frame.frame_number, time.perf_counter())
        return False


class BusyMeter:
    """The longest gap between 1 ms timer ticks on the GUI thread (ms)."""

    def __init__(self):
        self.last, self.longest = None, 0.0
        self.timer = QTimer()
        self.timer.setTimerType(Qt.TimerType.PreciseTimer)
        self.timer.timeout.connect(self._tick)
        self.timer.start(1)

    def _tick(self) -> None:
        now = time.perf_counter()
        if self.last is not None:
            self.longest = max(self.longest, (now - self.last) * 1000.0 - 1.0)
        self.last = now


def live_run(app: QApplication, frames: list[Frame], cal, seconds: float) -> dict:
    station = build_simulated_station(tempfile.mkdtemp(prefix="armlab-bench-"), scene=(), pace=1.0)
    station.camera.stop()
    camera = ReplayCamera(frames)
    station.camera, station.calibration = camera, cal
    window = MainWindow(station)
    window.show()
    painter = PaintClock(window)
    camera.start()
    window.buttons["Detect blocks"].setChecked(True)
    shown, lags, blocks_frames = set(), [], set()

    def on_frame(result) -> None:
        shown.add(result.frame.frame_number)
        blocks_frames.add(result.overlays.blocks_frame)
        if window.hover_frame >= 0:
            lags.append(result.frame.frame_number - window.hover_frame)

    window.worker.frame_ready.connect(on_frame)
    end = time.perf_counter() + 2.0
    while time.perf_counter() < end:  # warm-up: first frames, bird's-eye maps, detector set-up
        app.processEvents()
    point = window.video.to_widget(*cal.world_to_pixel([[100.0, 250.0, 0.0]])[0])
    QTest.mouseMove(window.video, QPoint(round(point.x()), round(point.y())))
    shown.clear()
    lags.clear()
    meter = BusyMeter()
    first = camera.published and max(camera.published)
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        app.processEvents()
        time.sleep(0.0005)
    last = max(camera.published)
    meter.timer.stop()
    window.shutdown()
    camera.stop()
    station.close()
    expected = range(first + 1, last - 2)
    latency = [(painter.painted[n] - camera.published[n]) * 1000.0 for n in expected if n in painter.painted]
    return {
        "published": len(expected),
        "dropped": sum(1 for n in expected if n not in shown),
        "latency": latency,
        "gui_busy_ms": meter.longest,
        "hover_lag": max(lags) if lags else math.inf,
        "blocks_hz": len(blocks_frames) / seconds,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0, help="length of the live run (s)")
    parser.add_argument("--frames", type=int, default=90, help="distinct frames rendered for the replay")
    args = parser.parse_args(argv)
    app = QApplication.instance() or QApplication(sys.argv[:1])
    frames = arm_frames(args.frames)
    cal = calibrate(replace(frames[0]))
    costs = stage_costs(frames, cal)
    print(f"Per-frame pipeline, 1280×720, {len(frames)} frames, serial (ms)")
    print(f"  {'stage':<10}{'median':>9}{'p95':>9}")
    for key, values in costs.items():
        median, p95 = stats(values)
        print(f"  {key:<10}{median:9.2f}{p95:9.2f}")
    run = live_run(app, frames, cal, args.seconds)
    latency = stats(run["latency"]) if run["latency"] else (math.inf, math.inf)
    checks = [
        ("frames dropped at 30 fps (blocks on)", f"{run['dropped']} of {run['published']}", run["dropped"] == 0),
        ("frame-to-screen latency, median / p95", f"{latency[0]:.1f} / {latency[1]:.1f} ms", True),
        ("longest GUI-thread busy stretch", f"{run['gui_busy_ms']:.1f} ms (target ≤ {MAX_GUI_BUSY_MS:.0f})",
         run["gui_busy_ms"] <= MAX_GUI_BUSY_MS),
        ("hover readout behind the image", f"{run['hover_lag']} frame(s) (target ≤ {MAX_HOVER_LAG_FRAMES})",
         run["hover_lag"] <= MAX_HOVER_LAG_FRAMES),
        ("block detections per second", f"{run['blocks_hz']:.1f} Hz", True),
    ]
    load = ", ".join(f"{v:.1f}" for v in os.getloadavg())
    print(f"\nStation window live for {args.seconds:.0f} s at {FPS:.0f} fps, Blocks view, block detection on "
          f"(load average {load} on {os.cpu_count()} cores)")
    for name, value, ok in checks:
        print(f"  {name:<40}{value:<28}{'ok' if ok else 'MISSED'}")
    return 0 if all(ok for *_, ok in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
