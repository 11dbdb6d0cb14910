"""The simulated arm as it truly is against what its encoders say: joint offsets, backlash play and gravity sag
growing with reach and payload (rad, mm, g; world frame).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armlab.kinematics.fk import joint_frames
from armlab.kinematics.geometry import RX200, ArmGeometry

GRAVITY = 9.81e-3
"""N per gram."""
LINK_MASSES = ((0, 0.5, 200.0), (1, 0.0, 90.0), (1, 0.5, 120.0), (2, 0.0, 170.0), (2, 0.5, 150.0))
"""Point masses lumping the RX200's links and servos for the gravity sag: (link, fraction along it, grams).

Link 0 runs shoulder → elbow, 1 elbow → wrist_angle axis, 2 wrist_angle axis → tip; the payload sits at the tip.
"""


@dataclass(frozen=True)
class ArmImperfections:
    """How the true arm differs from what its encoders say (rad).

    ``joint_offsets``: true − encoder angle per joint (waist … wrist_rotate). ``backlash``: full width of each
    joint's dead band; the output lags the motor by up to half of it on the side of the last motion.
    ``sag_compliance``: extra (shoulder, elbow, wrist_angle) angle per N·mm of gravity torque about that joint,
    so the sag grows with horizontal reach and payload.
    """

    joint_offsets: tuple[float, float, float, float, float] = (0.0,) * 5
    backlash: tuple[float, float, float, float, float] = (0.0,) * 5
    sag_compliance: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @classmethod
    def ideal(cls) -> ArmImperfections:
        """No imperfections: the true arm is exactly its encoders."""
        return cls()

    @classmethod
    def realistic(cls, seed: int = 0) -> ArmImperfections:
        """A plausible RX200 (5–20 mm tip error across the workspace before correction), fixed per ``seed``.

        Offsets of 0.25–0.6° (waist, wrist_rotate) and 0.3–0.8° (shoulder, elbow, wrist_angle) with random signs;
        backlash 0.2–0.3°; a sag of about 3 mm near the base and 10–15 mm at full reach.
        """
        rng = np.random.default_rng(seed)
        spans = np.radians([[0.25, 0.6], [0.3, 0.8], [0.3, 0.8], [0.3, 0.8], [0.25, 0.6]])
        offsets = rng.uniform(spans[:, 0], spans[:, 1]) * rng.choice([-1.0, 1.0], size=5)
        backlash = np.radians(rng.uniform(0.2, 0.3, size=5))
        return cls(tuple(offsets.tolist()), tuple(backlash.tolist()), (1.1e-5, 1.7e-5, 0.7e-5))


    def true_joints(self, q_encoder, play, payload_g: float, geometry: ArmGeometry = RX200) -> np.ndarray:
        """True joint angles (rad) for encoder angles ``q_encoder`` (rad): the offsets, the backlash ``play``
        (rad per joint, as ``play_after`` tracks it) and the gravity sag under ``payload_g`` grams."""
        true = np.asarray(q_encoder, dtype=float) + np.asarray(self.joint_offsets) + play
        sag = np.asarray(self.sag_compliance) * gravity_torques(true, payload_g, geometry)
        true[1:4] += sag
        return true

    def play_after(self, play: np.ndarray, motion: np.ndarray) -> np.ndarray:
        """The backlash play (rad per joint) once the motors have moved by ``motion`` (rad) from where it was
        ``play``: the output stays put until the motor has taken up the dead band."""
        half = np.asarray(self.backlash) / 2.0
        return np.clip(play - motion, -half, half)


def gravity_torques(q, payload_g: float = 0.0, geometry: ArmGeometry = RX200) -> np.ndarray:
    """Gravity torque (N·mm) about the shoulder, elbow and wrist_angle axes at joint angles ``q`` (rad).

    Each joint carries the masses beyond it. Positive torque tips the arm forward and down, the direction of
    positive angles of those joints.
    """
    frames = joint_frames(q, geometry)
    pivots = [frames[i][:3, 3] for i in (1, 2, 3)]
    ends = [*pivots[1:], frames[5][:3, 3]]
    masses = [(link, pivots[link] + f * (ends[link] - pivots[link]), grams) for link, f, grams in LINK_MASSES]
    masses.append((2, ends[2], payload_g))
    heading = np.array([-math.sin(q[0]), math.cos(q[0]), 0.0])
    return np.array(
        [
            sum(GRAVITY * g * float((p - pivot) @ heading) for link, p, g in masses if link >= j)
            for j, pivot in enumerate(pivots)
        ]
    )

