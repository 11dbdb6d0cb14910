"""The simulated RealSense: renders the workcell's world and arm at each frame time of the workcell's clock.

The servos, the world and this camera share one clock, so every image shows the arm where its true joints
were at the frame's timestamp. Frames carry K and distortion (px), depth in mm (``depth_scale`` 0.001), the
timestamp (s, workcell clock), the encoder joint angles (rad; the true ones if the workcell has no encoders)
and the gripper opening (mm). ``ground_truth`` gives what each recent frame was rendered from.
"""

from __future__ import annotations

import logging
import threading
from collections import deque

import numpy as np

from armlab.errors import HardwareError
from armlab.hardware.camera import Camera, Frame
from armlab.hardware.sim.render import CameraModel, Renderer, RenderResult

log = logging.getLogger(__name__)

POLL_S = 0.05
"""Longest real-time wait between checks for a new frame or a stop request (s)."""
GROUND_TRUTH_KEPT = 16


class SimCamera(Camera):
    """A ``Camera`` over a ``Workcell``: ``fps`` frames per second of workcell-clock time.

    ``model`` defaults to the lab camera; ``noise`` and ``seed`` go to the ``Renderer`` (lighting and noise), and
    ``renderer_options`` (``depth_bias_mm``, ``depth_scale``, ``lighting``) too.
    """

    name = "simulated RealSense"

    def __init__(self, workcell, model: CameraModel | None = None, fps: float = 30.0, noise: bool = True,
                 seed: int = 0, **renderer_options):
        self.workcell = workcell
        self.clock = workcell.clock
        self.fps = float(fps)
        self.renderer = Renderer(model, noise=noise, seed=seed, **renderer_options)
        self.model = self.renderer.model
        self._cond = threading.Condition()
        self._latest: Frame | None = None
        self._returned = -1
        self._truth: deque[tuple[int, RenderResult]] = deque(maxlen=GROUND_TRUTH_KEPT)
        self._error: str | None = None
        self._running = False
        self._thread: threading.Thread | None = None

    def start(self) -> None:
        if self._running:
            return
        self._running = True
        self._error = None
        self._thread = threading.Thread(target=self._run, name="sim-camera", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._running = False
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None

    def read(self, timeout: float = 1.0) -> Frame:
        """The next frame newer than the last one returned; ``timeout`` in workcell-clock seconds."""
        deadline = self.clock.now() + timeout
        with self._cond:
            while self._latest is None or self._latest.frame_number == self._returned:
                if self._error is not None:
                    raise HardwareError(f"{self.name} stopped: {self._error}")
                if not self._running:
                    raise HardwareError(f"{self.name} is not started; call start() first")
                remaining = deadline - self.clock.now()
                if remaining <= 0:
                    raise HardwareError(f"no frame from the {self.name} within {timeout:g} s")
                self._cond.wait(min(remaining / self._speed(), POLL_S))
            self._returned = self._latest.frame_number
            return self._latest

    def latest(self) -> Frame | None:
        with self._cond:
            return self._latest

    def ground_truth(self, frame_number: int | None = None) -> RenderResult:
        """What frame ``frame_number`` (default: the newest) was rendered from: true camera pose, K, the objects,
        the label image, the true joints and gripper opening. Only the last few frames are kept."""
        with self._cond:
            for number, result in reversed(self._truth):
                if frame_number is None or number == frame_number:
                    return result
        raise KeyError(f"no ground truth kept for frame {frame_number}")

    def capture(self, frame_number: int) -> tuple[Frame, RenderResult]:
        """Render one frame of the workcell now (also what the capture thread calls)."""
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

    def _speed(self) -> float:
        """How many clock seconds pass per real second."""
        return getattr(self.clock, "speed", 1.0)

    def _run(self) -> None:
        period = 1.0 / self.fps
        due = self.clock.now()
        number = 0
        while self._running:
            wait = due - self.clock.now()
            if wait > 0:
                self.clock.sleep(min(wait, POLL_S * self._speed()))
                continue
            try:
                frame, result = self.capture(number)
            except Exception as e:
                log.exception("simulated camera failed")
                with self._cond:
                    self._error = f"{type(e).__name__}: {e}"
                    self._running = False
                    self._cond.notify_all()
                return
            with self._cond:
                self._latest = frame
                self._truth.append((number, result))
                self._cond.notify_all()
            number += 1
            due = max(due + period, self.clock.now())
