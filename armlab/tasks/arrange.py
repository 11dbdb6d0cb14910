"""Filling target slots from what the camera sees, without deadlocks (world frame, mm; clock s).

Slots are filled in order. A slot already holding the right block is left alone; otherwise the nearest
matching block not already serving another slot is moved there, and a wrong block on the slot is first set
aside on a free buffer spot (``Planner.transfer``). ``unstack`` takes pre-stacked blocks apart first so every
block can be seen. Every step either moves a block or ends the routine with a reason.
"""

from __future__ import annotations

import math

from armlab.block_sizes import CUBE_EDGE_MM
from armlab.errors import ArmLabError
from armlab.planning.motion import set_gripper
from armlab.planning.planner import Planner
from armlab.station.routines import Routine, Say
from armlab.tasks.layouts import Slot
from armlab.vision.blocks import Block

SLOT_RADIUS_MM = 22.0
"""How far from a slot's centre its block may sit (mm)."""
LEVEL_TOLERANCE_MM = 12.0
UNSTACK_MOVES = 40
STUCK_RADIUS_MM = 40.0
"""Stacked blocks this close (mm) to one that could not be taken off, or to where it stood, are left too (it
may lie over them, no longer seen as a block: a missed grasp can tip it onto the edge of the one below)."""
ARRANGE_PASSES = 2
"""Passes over the slots: a second one fills slots emptied after their turn."""


def holds(slot: Slot, block) -> bool:
    """True when ``block`` (a detection) sits on ``slot`` with its size and colour, at its level; a block of
    the slot's own colour also lower (a stack short of a block, one not found, grows on without a gap)."""
    above = block.z - slot.support_z - CUBE_EDGE_MM[slot.size]
    return (block.size == slot.size and (slot.color is None or block.color == slot.color)
            and math.hypot(block.x - slot.x, block.y - slot.y) < SLOT_RADIUS_MM
            and (abs(above) < LEVEL_TOLERANCE_MM or (slot.color is not None and above < 0.0)))


def filled(planner: Planner, slot: Slot) -> bool:
    """True when the slot's block is seen, or (hidden under it) a block is seen higher up on the same spot."""
    top = slot.support_z + CUBE_EDGE_MM[slot.size]
    return any(holds(slot, b) or (math.hypot(b.x - slot.x, b.y - slot.y) < SLOT_RADIUS_MM
                                  and b.z > top + LEVEL_TOLERANCE_MM) for b in planner.scene.blocks)


def _support(planner: Planner, slot: Slot) -> float:
    """The surface (mm) a stacked slot's block goes on: the top of the stack as measured, unless something
    stands higher than the slot's level (it is then cleared first); a stack short of a block (one not found)
    so grows on from the block that is there, without a gap."""
    measured = planner.scene.surface_at(slot.x, slot.y, SLOT_RADIUS_MM)
    return measured if slot.level and measured < slot.support_z + LEVEL_TOLERANCE_MM else slot.support_z


def _serving(planner: Planner, slots) -> set[int]:
    """Indices of seen blocks that already fill one of ``slots``."""
    return {i for i, b in enumerate(planner.scene.blocks) if any(holds(s, b) for s in slots)}


def unstack(planner: Planner, spare, deadline: float, keep=()) -> Routine:
    """Set every block that sits on another aside on the board (tops first), except those filling ``keep``,
    until the clock passes ``deadline`` (s). A block that cannot be taken off is left, with what is near it,
    and the others are taken apart; ``arrange`` then reports what is missing."""
    failed: list[Block] = []
    for _ in range(UNSTACK_MOVES):
        if planner.parts.clock.now() > deadline:
            return
        busy = _serving(planner, keep)
        kinds = {(f.color, f.size) for f in failed}
        stuck = failed + [b for b in planner.scene.blocks if (b.color, b.size) in kinds]
        stacked = [b for i, b in enumerate(planner.scene.blocks)
                   if i not in busy and b.z > CUBE_EDGE_MM[b.size] + LEVEL_TOLERANCE_MM
                   and all(math.hypot(b.x - s.x, b.y - s.y) > STUCK_RADIUS_MM for s in stuck)
                   and (b.color, b.size) not in kinds]
        if not stacked:
            return
        top = max(stacked, key=lambda b: b.z)
        spot = planner.scene.free_spot(top.size, spare)
        yield Say(f"Unstacking the {top.color} {top.size} block")
        try:
            yield from planner.transfer(top, *spot, support_z=0.0, spare_spots=spare)
        except ArmLabError as error:
            yield Say(f"Unstacking the {top.color} block failed: {error}; leaving it")
            failed.append(top)
            yield from recover(planner, spare)
    yield Say(f"Unstacking stopped after {UNSTACK_MOVES} moves")


def recover(planner: Planner, spare) -> Routine:
    """After a failed transfer: set down anything still held (or let go of it), then look again."""
    if planner.held is not None:
        try:
            yield from planner.place(*planner.scene.free_spot(planner.held.size, spare), 0.0)
        except ArmLabError as error:
            yield Say(f"could not set the block aside ({error}); letting go")
            planner.held = None
            yield from set_gripper(planner.parts, "open")
    yield from planner.look()


def arrange(planner: Planner, slots: list[Slot], spare, deadline: float, finger_yaw: float | None = None,
            precision_mm: float | None = None, confirm: bool = True) -> Routine:
    """Fill ``slots`` in order from the blocks seen, until done or the clock passes ``deadline`` (s); returns
    a status line saying how many slots are filled and why it stopped. ``finger_yaw``, ``precision_mm`` and
    ``confirm`` are passed on to ``Planner.transfer``; without ``confirm`` the camera looks once after a pass
    instead of after every placement. A slot emptied after its turn (its block set aside as in the way of a
    later one) is filled on a second pass."""
    status = ""
    for _ in range(ARRANGE_PASSES):
        status = yield from _fill(planner, slots, spare, deadline, finger_yaw, precision_mm, confirm)
        if all(filled(planner, s) for s in slots) or planner.parts.clock.now() > deadline:
            break
    return status


def _fill(planner: Planner, slots: list[Slot], spare, deadline: float, finger_yaw, precision_mm, confirm
          ) -> Routine:
    """One pass of ``arrange`` over the slots; returns its status line."""
    clock = planner.parts.clock
    missing, failed, unseen = [], [], 0
    for n, slot in enumerate(slots):
        if clock.now() > deadline:
            return f"time is up with {n} of {len(slots)} slots done"
        if filled(planner, slot):
            continue
        if any(f.x == slot.x and f.y == slot.y and f.level < slot.level for f, _ in failed):
            continue  # the stack below could not be built
        busy = _serving(planner, slots[:n] + slots[n + 1:])
        candidates = [b for i, b in enumerate(planner.scene.blocks) if i not in busy and b.size == slot.size
                      and (slot.color is None or b.color == slot.color)]
        if not candidates:
            if slot.color is not None:
                missing.append(f"{slot.color} {slot.size}")
            continue
        block = min(candidates, key=lambda b: math.hypot(b.x - slot.x, b.y - slot.y) + b.z * -2.0)
        yield Say(f"Moving the {block.color} {block.size} block to slot {n + 1}/{len(slots)}")
        try:
            yield from planner.transfer(block, slot.x, slot.y, _support(planner, slot), finger_yaw, spare,
                                        precision_mm=precision_mm, confirm=confirm)
            unseen += not confirm
        except ArmLabError as error:  # go on with the other slots; the reason is reported at the end
            failed.append((slot, str(error)))
            yield from recover(planner, spare)
    if unseen:
        yield from planner.look()
    done = sum(filled(planner, s) for s in slots)
    note = f"; not found: {', '.join(missing)}" if missing else ""
    note += "".join(f"; slot at ({f.x:.0f}, {f.y:.0f}) level {f.level} failed: {why}" for f, why in failed)
    return f"{done} of {len(slots)} slots filled{note}"
