"""The blocks of the lab's set, the one home of their sizes (mm): large and small cubes by their edge."""

from __future__ import annotations

CUBE_EDGE_MM = {"large": 38.0, "small": 25.0}
"""A cube's edge (mm) by size class."""
