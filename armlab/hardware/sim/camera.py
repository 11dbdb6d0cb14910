"""The simulated RealSense: renders the workcell's world and arm at ``fps`` frames per second of the workcell's
clock, each frame when it is first asked for.

A real camera delivers a frame every 1/fps s; frame k shows the scene at some moment of its period. Here frame k
is rendered the first time ``latest`` or ``read`` is called in its period, showing the world and the arm as
they are at that call (its timestamp), so no computer time is spent on frames nobody looks at and the same run
shows the same frames on any computer. Frames carry K and distortion (px), depth in mm (``depth_scale`` 0.001),
the timestamp (s, workcell clock), the encoder joint angles (rad) and the gripper opening (mm).
``ground_truth`` gives what each recent frame was rendered from.
"""

from __future__ import annotations

import math
import threading
from collections import deque

import numpy as np

from armlab.errors import HardwareError
from armlab.hardware.camera import Camera, Frame
from armlab.hardware.sim.render import CameraModel, Renderer, RenderResult

GROUND_TRUTH_KEPT = 16


class SimCamera(Camera):
    """A ``Camera`` over a ``Workcell``: ``fps`` frames per second of workcell-clock time.

    ``model`` defaults to the lab camera; ``noise`` and ``seed`` go to the ``Renderer`` (the station's look it
    draws, its lighting and noise), and ``renderer_options`` (``look``, ``depth_bias_mm``, ``lighting``, …) too.
    """

    name = "simulated RealSense"

    def __init__(self, workcell, model: CameraModel | None = None, fps: float = 30.0, noise: bool = True,
                 seed: int = 0, **renderer_options):
        self.workcell = workcell
        self.clock = workcell.clock
        self.fps = float(fps)
        self.renderer = Renderer(model, noise=noise, seed=seed, **renderer_options)
        self.model = self.renderer.model
        self._render_lock = threading.Lock()
        """Held while a frame is rendered (the renderer keeps caches); it waits on nothing of the clock's."""
        self._latest: Frame | None = None
        self._returned = -1
        self._truth: deque[tuple[int, RenderResult]] = deque(maxlen=GROUND_TRUTH_KEPT)
        self._running = False

    def start(self) -> None:
        self._running = True

    def stop(self) -> None:
        self._running = False

    def read(self, timeout: float = 1.0) -> Frame:
        """The next frame newer than the last one returned; ``timeout`` in workcell-clock seconds (a frame
        comes within one frame period, so it only matters when that is longer)."""
        self._check_running()
        frame = self._current()
        if frame.frame_number == self._returned:
            wait = (frame.frame_number + 1) / self.fps - self.clock.now()
            if wait > timeout:
                raise HardwareError(f"no frame from the {self.name} within {timeout:g} s")
            self.clock.sleep(max(wait, 0.0))
            frame = self._current()
        self._returned = frame.frame_number
        return frame

    def latest(self) -> Frame | None:
        return self._current() if self._running else self._latest

    def ground_truth(self, frame_number: int | None = None) -> RenderResult:
        """What frame ``frame_number`` (default: the newest) was rendered from: true camera pose, K, the objects,
        the label image, the true joints and gripper opening. Only the last few frames are kept."""
        with self._render_lock:
            for number, result in reversed(self._truth):
                if frame_number is None or number == frame_number:
                    return result
        raise KeyError(f"no ground truth kept for frame {frame_number}")

    def capture(self, frame_number: int) -> tuple[Frame, RenderResult]:
        """Render one frame of the workcell now."""
        timestamp = self.clock.now()
        joints, gripper_mm = self.workcell.arm_state()
        reported = np.asarray(self.workcell.encoder_joints()[0], float)
        result = self.renderer.render(self.workcell.world, joints, gripper_mm)
        for array in (result.color, result.depth, result.labels):
            array.setflags(write=False)
        frame = Frame(color=result.color, depth=result.depth, K=result.K, distortion=result.distortion,
                      depth_scale=0.001, timestamp=timestamp, frame_number=frame_number, joints=reported,
                      gripper_mm=float(gripper_mm))
        return frame, result

    def _check_running(self) -> None:
        if not self._running:
            raise HardwareError(f"{self.name} is not started; call start() first")

    def _current(self) -> Frame:
        """The frame of the present frame period, rendered now if it has not been yet."""
        number = math.floor(self.clock.now() * self.fps + 1e-9)
        with self._render_lock:
            if self._latest is None or self._latest.frame_number < number:
                frame, result = self.capture(number)
                self._latest = frame
                self._truth.append((number, result))
            return self._latest
