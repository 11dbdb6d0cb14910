"""The simulated workcell: one clock, the RX200's virtual servo chain and the world, tied by a physics thread.

The physics thread wakes every ``PHYSICS_PERIOD_S`` of simulated time, reads the servos' present angles (rad)
and steps the world, so a grasp, a carried block or a collision follows whatever the driver commands over the
pty. The world is also stepped before the chain answers each packet, so what the driver reads never runs
ahead of the world. The world tells the gripper servo where a block stops its fingers. Everything runs on one
``SimClock``: however busy the computer, a run goes the same way.

The angles are what each servo's Present Position reads, so until the driver has written the Interbotix Drive
Modes (reverse on elbow and wrist_angle) those two read, and the world sees them, negated.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Sequence

import numpy as np

from armlab.board import DEFAULT_BOARD, BoardLayout
from armlab.clock import Clock
from armlab.hardware.sim.arm_model import ArmImperfections
from armlab.hardware.sim.objects import SimObject, default_dims
from armlab.hardware.sim.props import hand_visit
from armlab.hardware.sim.servos import rx200_chain
from armlab.hardware.sim.sim_board import elevated_tags
from armlab.hardware.sim.world import World
from armlab.kinematics.gripper import opening_from_angle
from armlab.sim_clock import SimClock

log = logging.getLogger(__name__)

ARM_SERVO_IDS = (1, 2, 4, 5, 6)
"""Servo IDs of waist, shoulder, elbow, wrist_angle and wrist_rotate (ID 3 shadows the shoulder)."""
GRIPPER_SERVO_ID = 7
PHYSICS_PERIOD_S = 0.01
"""Virtual seconds between physics steps (100 Hz)."""
FEED_HAND_ID = 2000
"""Object id of the simulated team member's hand that sets fed blocks down (above every block's and pedestal's)."""
FEED_HAND_HEIGHT_MM = 60.0
"""How high above the board (mm) that hand hovers while it sets a block down."""


class Workcell:
    """A simulated RX200 workcell: ``clock`` (a new unpaced SimClock by default), ``chain`` (open its
    ``port_name`` with the real dynamixel-sdk) and ``world``: the objects of ``scene`` on ``board`` with its tags
    and, for ``tag_spots`` {tag id: (x, y, height) mm} (e.g. ``sim_board.ELEVATED_TAG_SPOTS``), elevated tags on
    pedestals. ``imperfections`` defaults to ``ArmImperfections.realistic(seed)``; ``servo_models`` as for
    ``rx200_chain``.
    """

    def __init__(
        self,
        clock: Clock | None = None,
        scene: Sequence[SimObject] | None = None,
        imperfections: ArmImperfections | None = None,
        seed: int = 0,
        tag_spots: dict[int, tuple[float, float, float]] | None = None,
        servo_models: dict[int, int] | None = None,
        board: BoardLayout = DEFAULT_BOARD,
    ):
        self.clock = clock if clock is not None else SimClock()
        self.chain = rx200_chain(self.clock, servo_models)
        self._arm = [self.chain.servo(i) for i in ARM_SERVO_IDS]
        self._gripper = self.chain.servo(GRIPPER_SERVO_ID)
        extra_tags, pedestals = elevated_tags(tag_spots) if tag_spots else ((), ())
        self.world = World(
            objects=[*pedestals, *(scene or ())],
            tags=board.tags + extra_tags,
            board=board,
            imperfections=imperfections if imperfections is not None else ArmImperfections.realistic(seed),
            gripper_servo=self._gripper,
            seed=seed,
        )
        self.chain.before_answer = self.step
        self._stop = threading.Event()
        self._thread = None

    @property
    def port_name(self) -> str:
        """Path of the virtual serial port the driver opens."""
        return self.chain.port_name

    def encoder_joints(self) -> tuple[np.ndarray, float]:
        """(joint angles the servos report, rad; gripper servo angle, rad)."""
        return np.array([s.joint_angle() for s in self._arm]), self._gripper.joint_angle()

    def step(self) -> None:
        """One physics update at the clock's present time."""
        q, gripper = self.encoder_joints()
        self.world.step(q, gripper, self.clock.now())

    def arm_state(self) -> tuple[np.ndarray, float]:
        """(true joint angles, rad, as the world sees the arm; finger opening, mm) for drawing the arm."""
        q, gripper = self.encoder_joints()
        return self.world.true_joints(q), opening_from_angle(gripper)

    def feed_block(self, spot, hand: bool = False) -> None:
        """Set a large red block down at ``spot`` (x, y world mm) as a team member would: at once, or with
        ``hand`` under a hand that reaches in over the spot from the board's nearest edge, the block appearing
        while it stays, before it withdraws (``props.HandVisit``, from the clock's present time)."""
        new_id = max((o.id for o in self.world.objects if not o.scenery), default=0) + 1
        block = SimObject(new_id, "cube", "red", "large", *spot, 0.0, 0.0, default_dims("cube", "large"))
        if not hand:
            self.world.add(block)
            return
        visit = hand_visit(FEED_HAND_ID, self.world.board, spot, FEED_HAND_HEIGHT_MM, self.clock.now())
        self.world.script(FEED_HAND_ID, visit)
        self.world.add_at(block, visit.arrival + visit.stay_s / 2)

    def move_joint_by_hand(self, joint: int, angle: float) -> None:
        """Turn joint ``joint`` (0 waist … 4 wrist_rotate) of the limp arm by hand so that it reads ``angle``
        rad (torque must be off)."""
        self._arm[joint].move_by_hand(float(angle))

    def guide_by_hand(self, q) -> None:
        """Put the limp arm at joint angles ``q`` (rad, waist … wrist_rotate) as a hand would (torque off)."""
        for joint, angle in enumerate(q):
            self.move_joint_by_hand(joint, angle)

    def start(self) -> Workcell:
        """Open the servo port and start the physics thread (no-op when running)."""
        if self._thread is None:
            self.chain.start()
            self._stop.clear()
            self._thread = self.clock.thread(self._run, "workcell-physics")
            self._thread.start()
        return self

    def stop(self) -> None:
        """Stop the physics thread and close the servo port for good (the port path is removed)."""
        if self._thread is not None:
            self._stop.set()
            self._thread.join()
            self._thread = None
        self.chain.stop()

    def __enter__(self) -> Workcell:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def _run(self) -> None:
        """Step every ``PHYSICS_PERIOD_S``; a failing step is logged (once per distinct error) and skipped."""
        last_error = ""
        while not self._stop.is_set():
            try:
                self.step()
                last_error = ""
            except Exception as exc:
                if repr(exc) != last_error:
                    log.exception("workcell physics step failed; the world stays as it was")
                last_error = repr(exc)
            self.clock.sleep(PHYSICS_PERIOD_S)
