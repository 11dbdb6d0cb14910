"""One-off simulated frames with their ground truth, for tests, benchmarks and offline tools (mm, rad)."""

from __future__ import annotations

import numpy as np

from armlab.hardware.camera import Frame
from armlab.hardware.sim.render import CameraModel, Renderer, RenderResult, lab_camera
from armlab.hardware.sim.station_look import StationLook
from armlab.hardware.sim.world import World
from armlab.kinematics.geometry import SLEEP


def simulated_frame(objects=(), camera: CameraModel | None = None, camera_seed: int | None = None, joints=SLEEP,
                    gripper_mm: float = 40.0, tags=None, noise: bool = True, seed: int = 3,
                    look: StationLook | None = None, **renderer_options) -> tuple[Frame, RenderResult]:
    """A Frame of a world holding ``objects`` (arm at ``joints``) and ``tags`` (None: the board's) and the
    RenderResult it was made from.

    ``camera`` defaults to the lab camera ``lab_camera(camera_seed)``; ``look`` is the station's look (None: a
    real station's, ``StationLook.sample(camera_seed or 0)``, so that frames of one camera seed come from one
    station whatever their noise ``seed``; ``StationLook.ideal()``: the clean look); ``renderer_options`` go to
    ``Renderer`` (``lighting``, ``depth_bias_mm``, ``depth_scale``).
    """
    world = World(objects=objects, tags=tags)
    model = camera or lab_camera(camera_seed)
    look = look or StationLook.sample(camera_seed or 0)
    renderer = Renderer(model, noise=noise, seed=seed, look=look, **renderer_options)
    result = renderer.render(world, joints, gripper_mm)
    frame = Frame(result.color, result.depth, result.K, result.distortion, joints=np.asarray(joints, float),
                  gripper_mm=gripper_mm)
    return frame, result


def ray_plane_points(result: RenderResult, pixels, plane_z: float) -> np.ndarray:
    """Where the true camera rays through undistorted ``pixels`` (N×2) meet the plane z = ``plane_z`` (N×3)."""
    pixels = np.asarray(pixels, dtype=float).reshape(-1, 2)
    rays = np.column_stack([pixels, np.ones(len(pixels))]) @ np.linalg.inv(result.K).T
    T = result.T_world_camera
    origin, directions = T[:3, 3], rays @ T[:3, :3].T
    scale = (plane_z - origin[2]) / directions[:, 2]
    return origin + directions * scale[:, None]
