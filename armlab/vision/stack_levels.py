"""How many blocks stand under a visible top face, and which: from the face's height, size and the rims of larger
blocks around it (world frame, mm).

Larger blocks lie under smaller ones: under a large block only large ones; under a small one small ones down to
the large block whose rim shows around it (seen beside the face, or measured as a supporting face), large ones
below that. Height alone cannot tell 38 + 38 + 25 mm from 4 × 25 mm (1 mm apart), so a rim that fits the height
within ``RIM_PREFERENCE_MM`` of the best wins.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from armlab.vision.blocks import DetectionConfig
    from armlab.vision.face_candidates import Candidate

RIM_PREFERENCE_MM = 2.0
"""How much worse (mm) a stack with a rim may fit a top face's height and still be preferred to one without."""
SUPPORT_STEP_MM = 5.0
"""How close (mm) a supporting face must lie to whole small blocks below a small top to count as a rim."""


@dataclass(frozen=True)
class StackFit:
    """A stack under a top face: the sizes of the blocks under it (bottom first) and how far (mm) the face's
    height is from what they add up to."""

    below: tuple[str, ...]
    error_mm: float

    @property
    def level(self) -> int:
        return len(self.below)


def stack_fit(c: Candidate, size: str, supports: list[Candidate], config: DetectionConfig) -> StackFit | None:
    """The stack under a top face of ``size``; None when no stack reaches the face's height within
    ``config.stack_tolerance_mm``."""
    z = c.face.z
    large, small = config.large_mm, config.small_mm
    if size == "large":
        options = [(round((z - large) / large), 0, None)]
    else:
        drops = set(c.rim_drops)
        for s in supports:
            k = round((z - s.face.z) / small)
            if k >= 1 and abs(z - s.face.z - k * small) < SUPPORT_STEP_MM:
                drops.add(k * small)
        options = [(0, round((z - small) / small), None)]
        options += [(round((z - d) / large), round(d / small) - 1, d) for d in sorted(drops)]
    top = large if size == "large" else small
    scored = []
    for n_large, n_small, rim in options:
        if n_large < 0 or n_small < 0:
            continue
        error = abs(z - top - n_small * small - n_large * large)
        scored.append((error - (RIM_PREFERENCE_MM if rim is not None else 0.0), error, n_large, n_small))
    if not scored:
        return None
    _, error, n_large, n_small = min(scored)
    if error > config.stack_tolerance_mm:
        return None
    return StackFit(("large",) * n_large + ("small",) * n_small, error)
