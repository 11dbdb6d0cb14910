"""Click to grab and click to place: the GUI turns a click into a world point (x, y mm) with the calibration;
these routines look at a fresh detection and pick the block there, or set the held block down there — on the
board or on top of whatever stands there. Both use the station's one planner, so what it holds and has learned
carries over between clicks."""

from __future__ import annotations

from armlab.station.routines import Routine

CLICK_RADIUS_MM = 30.0
"""How far from the click a block's centre may be."""


def click_grab(station, world_xy) -> Routine:
    """Pick up the top block nearest the clicked point (x, y mm)."""
    planner = station.planner
    yield from planner.look()
    block = planner.scene.block_at(*world_xy, radius=CLICK_RADIUS_MM)
    if block is None:
        return f"No block at ({world_xy[0]:.0f}, {world_xy[1]:.0f}) mm: click on a block's top face"
    held = yield from planner.pick(block)
    return f"Holding the {held.color} {held.size} block"


def click_place(station, world_xy) -> Routine:
    """Set the held block down at the clicked point (x, y mm), on the board or on the stack there."""
    planner = station.planner
    if planner.held is None:
        return "Nothing to place: click-grab a block first"
    yield from planner.look()
    x, y = world_xy
    support = planner.scene.surface_at(x, y)
    release = yield from planner.place(x, y, support)
    block = yield from planner.confirm(x, y, support, release)
    return f"Placed the {block.color} {block.size} block at ({block.x:.0f}, {block.y:.0f}, {block.z:.0f}) mm"
