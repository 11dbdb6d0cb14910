"""Clocks: everything in the station that waits or measures time takes one, so simulations can run faster.

``WallClock`` is real time. ``ScaledClock`` runs ``speed`` times faster than real time and is what the simulated
workcell, tests and benchmarks share, so the virtual servos, the world and the camera agree on the time.
Times are in seconds.
"""

from __future__ import annotations

import threading
import time
from typing import Protocol


class Clock(Protocol):
    """Something that tells the time (s) and can wait."""

    def now(self) -> float: ...

    def sleep(self, seconds: float) -> None: ...


class WallClock:
    """Real time: ``time.monotonic`` and ``time.sleep``."""

    speed = 1.0

    def now(self) -> float:
        return time.monotonic()

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            time.sleep(seconds)


class ScaledClock:
    """Virtual time that runs ``speed`` times faster than real time (thread-safe).

    ``now()`` starts at 0. ``sleep(s)`` waits s virtual seconds, that is s / speed real seconds.
    """

    def __init__(self, speed: float = 1.0):
        if speed <= 0:
            raise ValueError(f"clock speed must be positive, got {speed}")
        self._lock = threading.Lock()
        self._speed = float(speed)
        self._origin_real = time.monotonic()
        self._origin_virtual = 0.0

    @property
    def speed(self) -> float:
        return self._speed

    def set_speed(self, speed: float) -> None:
        """Change the speed factor from now on; virtual time stays continuous."""
        if speed <= 0:
            raise ValueError(f"clock speed must be positive, got {speed}")
        with self._lock:
            real = time.monotonic()
            self._origin_virtual += (real - self._origin_real) * self._speed
            self._origin_real = real
            self._speed = float(speed)

    def now(self) -> float:
        with self._lock:
            return self._origin_virtual + (time.monotonic() - self._origin_real) * self._speed

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            time.sleep(seconds / self._speed)
