"""The arm-error correction against the simulated arm's true kinematics (joint offsets and sag of a realistic
RX200): placements synthesised with the grasp model the correction assumes, then its prediction checked at
points it never saw."""

import math

import numpy as np
import pytest

from armlab.hardware.sim.arm_model import ArmImperfections
from armlab.hardware.sim.world import World
from armlab.kinematics.fk import fk_pox
from armlab.kinematics.ik import solve_ik
from armlab.planning.correction import Correction, Sample, pad_axis

GRASP_Z, PLACE_Z = 24.0, (24.0, 62.0, 100.0, 138.0)


def arm(seed: int):
    """(tip error (x, y) mm at a commanded tip point, pad axis there) for the realistic arm of ``seed``."""
    world = World(objects=[], imperfections=ArmImperfections.realistic(seed))

    def tip(point, roll=0.0):
        q = solve_ik(point, math.pi / 2, roll).best
        return world.tip_pose(q, load=30.0)[:2, 3] - np.asarray(point[:2]), pad_axis(fk_pox(q))

    return tip


def place(tip, correction: Correction, seen, target, roll: float = 0.0) -> Sample:
    """Pick the block at ``seen`` (x, y) with the wrist turned by ``roll`` (rad) and set it down at ``target``
    (x, y, z), corrected as the planner does."""
    grasp = np.array([*correction.command(*seen, GRASP_Z), GRASP_Z])
    error, pad_pick = tip(grasp, roll)
    offset = float((np.asarray(seen) - grasp[:2] - error) @ pad_pick)
    sent = np.array([*correction.command(*target), target[2]])
    error, pad_place = tip(sent)
    landed = sent[:2] + error + offset * pad_place
    return Sample(sent, landed, pad_place, np.asarray(seen, float), grasp, pad_pick)


def reachable(rng) -> tuple[float, float]:
    """A random (x, y) mm on the board within the arm's reach, off its mount."""
    while True:
        x, y = rng.uniform([-250, -80], [250, 280])
        if 150.0 < math.hypot(x, y) < 300.0 and (y > 40.0 or abs(x) > 150.0):
            return x, y


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_a_few_placements_predict_the_tip_error_everywhere(seed):
    tip = arm(seed)
    rng = np.random.default_rng(seed)
    correction = Correction()
    for _ in range(8):
        seen = rng.uniform([-200, 80], [200, 260])
        target = (*reachable(rng), rng.choice(PLACE_Z))
        correction.learn(place(tip, correction, seen, target, rng.uniform(-1.5, 1.5)))
    probes = [(x, y, z) for x, y in [(-200, -60), (200, -60), (-180, 120), (0, 150), (180, 120), (-150, 250),
                                     (0, 300), (150, 250)] for z in (GRASP_Z, 120.0)]
    raw = [np.linalg.norm(tip(p)[0]) for p in probes]
    left = [np.linalg.norm(tip(p)[0] - correction.error_at(*p)) for p in probes]
    assert max(raw) > 4.0  # the arm is off by several mm uncorrected
    assert max(left) < 2.0, (max(raw), max(left))


def test_the_uncertainty_shrinks_where_placements_were_seen():
    tip, correction = arm(0), Correction()
    before = correction.uncertainty_mm(0.0, 250.0, GRASP_Z)
    for x in (-150.0, 0.0, 150.0):
        correction.learn(place(tip, correction, (x, 200.0), (x + 20.0, 260.0, GRASP_Z), roll=x / 150.0))
    seen, far = correction.uncertainty_mm(0.0, 250.0, GRASP_Z), correction.uncertainty_mm(200.0, -80.0, GRASP_Z)
    assert seen < before / 3 and far > 2 * seen


def test_a_block_that_slid_is_not_learned():
    tip, correction = arm(1), Correction()
    for x in (-150.0, 0.0, 150.0):
        correction.learn(place(tip, correction, (x, 200.0), (x, 100.0, GRASP_Z)))
    theta = correction.theta.copy()
    good = place(tip, correction, (50.0, 250.0), (-50.0, 150.0, GRASP_Z))
    slid = Sample(good.sent, good.landed + (30.0, 0.0), good.pad_place, good.seen, good.grasp, good.pad_pick)
    correction.learn(slid)
    assert np.array_equal(correction.theta, theta) and len(correction.samples) == 3


def test_a_measured_landing_is_learned_however_far_the_model_misses_it():
    """A block set straight back down after a grasp that centred it shows an error the earlier landings
    cancelled out; the model misses it by more than a slide would, and learns it all the same."""
    tip, correction = arm(1), Correction()
    for x in (-150.0, 0.0, 150.0):
        correction.learn(place(tip, correction, (x, 200.0), (x, 100.0, GRASP_Z)))
    good = place(tip, correction, (50.0, 250.0), (-50.0, 150.0, GRASP_Z))
    shown = Sample(good.sent, good.landed + (30.0, 0.0), good.pad_place, good.seen, good.grasp, good.pad_pick)
    correction.learn(shown, measured=True)
    assert len(correction.samples) == 4
