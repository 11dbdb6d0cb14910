"""The RGB-D frame and the small camera interface every camera backend implements.

A ``Frame`` carries colour (H×W×3 uint8, BGR) and depth aligned to it (H×W uint16, millimetres once multiplied
by ``depth_scale`` × 1000; 0 = no data), the colour intrinsics K (3×3, px) and distortion (k1, k2, p1, p2, k3),
the depth scale (metres per depth unit), a timestamp (s, on the camera's clock) and a frame number. The
simulated camera also attaches the arm's joint angles (rad) and gripper opening (mm) at capture time.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Frame:
    """One aligned colour + depth capture. Arrays are treated as read-only once the frame exists."""

    color: np.ndarray
    depth: np.ndarray
    K: np.ndarray
    distortion: np.ndarray = field(default_factory=lambda: np.zeros(5))
    depth_scale: float = 0.001
    timestamp: float = 0.0
    frame_number: int = 0
    joints: np.ndarray | None = None
    gripper_mm: float | None = None

    @property
    def width(self) -> int:
        return int(self.color.shape[1])

    @property
    def height(self) -> int:
        return int(self.color.shape[0])

    def depth_mm(self) -> np.ndarray:
        """Depth in millimetres as float32 (0 where there is no data)."""
        return self.depth.astype(np.float32) * np.float32(self.depth_scale * 1000.0)


class Camera(ABC):
    """A source of ``Frame``s: start it, read frames, stop it (also usable as a context manager).

    Failures (no device, unplugged, unreadable recording) raise ``armlab.errors.HardwareError`` with a message
    that names the device or file and what to do.
    """

    name: str = "camera"

    @abstractmethod
    def start(self) -> None:
        """Open the device or recording and begin capturing."""

    @abstractmethod
    def stop(self) -> None:
        """Stop capturing and release the device; safe to call twice."""

    @abstractmethod
    def read(self, timeout: float = 1.0) -> Frame:
        """The next frame newer than the last one returned, waiting up to ``timeout`` seconds."""

    @abstractmethod
    def latest(self) -> Frame | None:
        """The newest frame captured so far without waiting, or None before the first."""

    def __enter__(self) -> Camera:
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
