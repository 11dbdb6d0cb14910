"""tagStandard41h12 bitmaps, read from the code table of the libapriltag that pupil_apriltags bundles.

A bitmap is 9×9 cells (uint8, 0 black / 255 white), row 0 at the tag's top. The detection square
(``width_at_border`` = 5 cells) is the outer edge of the white ring at cells 2..6; the outermost ring holds data.
"""

from __future__ import annotations

import ctypes
from functools import cache
from pathlib import Path

import numpy as np
import pupil_apriltags
from pupil_apriltags.bindings import _ApriltagFamily

FAMILY = "tagStandard41h12"


@cache
def _family() -> _ApriltagFamily:
    """The family struct created by the bundled library (kept alive for the process)."""
    lib_dir = Path(pupil_apriltags.__file__).parent / "lib64"
    lib = ctypes.CDLL(str(sorted(lib_dir.glob("libapriltag.so*"))[0]))
    create = getattr(lib, f"{FAMILY}_create")
    create.restype = ctypes.POINTER(_ApriltagFamily)
    return create().contents


def detection_cells() -> int:
    """Cells across the detection square (the family's ``width_at_border``)."""
    return int(_family().width_at_border)


@cache
def tag_bitmap(tag_id: int) -> np.ndarray:
    """The ``total_width``² bitmap of ``tag_id`` (uint8, 0/255, read-only), drawn like ``apriltag_to_image``."""
    fam = _family()
    if not 0 <= tag_id < fam.ncodes:
        raise ValueError(f"{FAMILY} has ids 0..{fam.ncodes - 1}, not {tag_id}")
    total, border = int(fam.total_width), int(fam.width_at_border)
    img = np.zeros((total, total), np.uint8)
    ring = border + (0 if fam.reversed_border else 2)
    lo = (total - ring) // 2
    img[lo : lo + ring, lo : lo + ring] = 255
    img[lo + 1 : lo + ring - 1, lo + 1 : lo + ring - 1] = 0
    b = (total - border) // 2
    code = int(fam.codes[tag_id])
    nbits = int(fam.nbits)
    for i in range(nbits):
        if code >> (nbits - 1 - i) & 1:
            x = ctypes.c_int32(fam.bit_x[i]).value + b
            y = ctypes.c_int32(fam.bit_y[i]).value + b
            img[y, x] = 255
    img.setflags(write=False)
    return img
