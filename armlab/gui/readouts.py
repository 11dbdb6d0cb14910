"""Text of the station's readouts, as plain functions: joint angles (deg), the gripper tip pose (world mm, ZYZ
Euler deg), the gripper opening (mm), servo health, and what lies under the mouse (pixel u, v, depth d mm;
world x, y, z mm). "—" stands wherever there is no valid value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armlab.gui.views import BIRDSEYE
from armlab.kinematics import fk_pox, pose_from_T
from armlab.vision.camera_model import sample_depth
from armlab.vision.workspace import arm_depth, base_zone, board_mask

DASH = "—"
HOVER_RADIUS_PX = 2
"""Half-size of the patch whose median depth the hover readout uses (px)."""
HIDDEN_NOTE_SHARE = 0.03
"""Share of the board the arm may hide before the blocks summary says so: the sleep pose hides about 1%, home
about 5.5% (beside the base, which is never counted)."""


def _deg(angle: float) -> str:
    return f"{math.degrees(angle):+.2f}°"


def _mm(value: float) -> str:
    return f"{value:+.1f} mm" if math.isfinite(value) else DASH


def joint_texts(state) -> list[str]:
    """Five joint angles in degrees (JOINT_NAMES order)."""
    if state is None:
        return [DASH] * 5
    return [_deg(a) for a in state.positions]


def tip_pose(q) -> tuple[float, float, float, float, float, float]:
    """Gripper tip (x, y, z mm, φ, θ, ψ rad, ZYZ) for joint angles ``q`` (rad)."""
    return tuple(float(v) for v in pose_from_T(fk_pox(np.asarray(q, float))))


def pose_texts(state) -> list[str]:
    """x, y, z (mm) and φ, θ, ψ (deg) of the gripper tip."""
    if state is None:
        return [DASH] * 6
    x, y, z, *angles = tip_pose(state.positions)
    return [_mm(x), _mm(y), _mm(z), *(_deg(a) for a in angles)]


def gripper_text(state, status: str = "") -> str:
    """The finger opening (mm) and what the gripper is doing."""
    if state is None:
        return DASH
    text = f"{state.gripper_opening_mm:.1f} mm"
    return f"{text} ({status})" if status and status != "idle" else text


GRIPPER_DONE = {"open": "Gripper open", "closed": "Gripper closed", "holding": "Gripper closed: holding a block",
                "blocked": "Gripper stopped opening: something is in the fingers' way",
                "idle": "Gripper stopped"}
"""What to say once the fingers have stopped, by the arm's gripper status."""


def gripper_done_text(status: str) -> str:
    """The status line for a gripper come to rest with ``status`` (one of ``GRIPPER_DONE``)."""
    return GRIPPER_DONE[status]


def health_lines(state) -> list[str]:
    """One line per servo: name, temperature (°C), voltage (V), and its hardware errors or "ok"."""
    if state is None or not state.health:
        return [f"servo health: {DASH}"]
    lines = []
    for h in state.health:
        errors = ", ".join(h.error_names) if h.hardware_error else "ok"
        lines.append(f"{h.servo_id} {h.joint:<15} {h.temperature_c:4.0f} °C {h.voltage_v:5.1f} V  {errors}")
    return lines


@dataclass(frozen=True)
class HoverReading:
    """What the mouse is over: camera pixel (u, v), depth d (mm, 0 = none), world point (mm) or None."""

    u: float
    v: float
    depth_mm: float
    world: tuple[float, float, float] | None

    @property
    def pixel_text(self) -> str:
        d = f"{self.depth_mm:.0f} mm" if self.depth_mm > 0 else DASH
        return f"({self.u:.0f}, {self.v:.0f}, {d})"

    @property
    def world_text(self) -> str:
        if self.world is None:
            return f"({DASH}, {DASH}, {DASH})"
        return "(" + ", ".join(f"{c:+.1f}" if math.isfinite(c) else DASH for c in self.world) + ") mm"


def hover_reading(view: str, pixel, frame, calibration) -> HoverReading | None:
    """The reading under ``pixel`` of ``view`` (a bird's-eye pixel goes back through the homography to the
    camera pixel); None when the mouse is over no camera pixel."""
    if view == BIRDSEYE:
        if calibration is None or calibration.birdseye is None:
            return None
        pixel = calibration.birdseye_to_pixel([pixel])[0]
    u, v = float(pixel[0]), float(pixel[1])
    if not (-0.5 <= u < frame.width - 0.5 and -0.5 <= v < frame.height - 0.5):
        return None
    depth = sample_depth(frame.depth, (u, v), HOVER_RADIUS_PX) * frame.depth_scale * 1000.0
    world = None
    if calibration is not None and depth > 0:
        point = calibration.pixel_to_world([(u, v)], [depth])[0]
        world = tuple(float(c) for c in point) if np.all(np.isfinite(point)) else None
    return HoverReading(u, v, depth, world)


def arm_hidden_share(frame, calibration, board, margin_mm: float) -> float:
    """Share (0–1) of the board's surface in the colour image that the arm hides at ``frame``'s joint angles: its
    silhouette as block detection cuts it out (solids grown by ``margin_mm``), less the base and turret, which
    stand at the board's edge whatever the pose; 0 without joint angles or a calibration."""
    if frame.joints is None or calibration is None:
        return 0.0
    surface = board_mask(calibration, board, height_mm=0.0) > 0
    arm = np.isfinite(arm_depth(calibration, frame.joints, frame.gripper_mm, margin_mm)) & (base_zone(calibration) == 0)
    return float(np.count_nonzero(arm & surface)) / max(1, int(np.count_nonzero(surface)))


def blocks_summary(detections, hidden_share: float = 0.0) -> str:
    """One line naming each block found (colour, size, x, y, z mm, stack level) and counting distractors; when
    the arm hides more than ``HIDDEN_NOTE_SHARE`` of the board (``hidden_share``, 0–1), it says so."""
    blocks = detections.blocks
    if not blocks:
        text = "No blocks found"
    else:
        items = [f"{b.color} {b.size} at ({b.x:+.0f}, {b.y:+.0f}, {b.z:.0f})" + (f" on {b.stack_level}"
                                                                              if b.stack_level else "")
                 for b in blocks]
        text = f"{len(blocks)} block{'s' if len(blocks) != 1 else ''} found: " + "; ".join(items) + " mm"
    if detections.distractors:
        text += f"; {len(detections.distractors)} other object(s) ignored"
    if hidden_share > HIDDEN_NOTE_SHARE:
        text += (f". The arm hides part of the board ({100 * hidden_share:.0f}%): press Sleep or move it aside to "
                 "see everything")
    return text
