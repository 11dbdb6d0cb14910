"""Sample frames of the simulated camera: a colour PNG and a colourised-depth PNG per scene.

usage: python -m armlab.hardware.sim.samples OUTDIR

Writes ``<scene>_color.png`` and ``<scene>_depth.png`` for every event level of
``armlab.hardware.sim.scenes.make_scene`` and for the checkpoint set-ups, each with the arm in a pose over the
board.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2
import numpy as np

from armlab.hardware.sim.render import Renderer, lab_camera
from armlab.hardware.sim.scenes import CHECKPOINT_HEIGHTS, SCENES, make_scene
from armlab.hardware.sim.world import World

SAMPLE_JOINTS = np.array([0.35, -0.2, 0.35, 1.1, 0.0])
"""The arm reaching over the board, a little to its left (rad)."""
SAMPLE_GRIPPER_MM = 50.0
DEPTH_RANGE_MM = (600.0, 1100.0)
"""Depth mapped onto the colour map (near → red, far → blue)."""


def sample_scenes(seed: int = 0) -> dict[str, World]:
    """Scene name → world: every level of every event, and the checkpoint stacks of each height."""
    worlds = {f"{name}_level{level}": World(make_scene(name, level, seed))
              for name, event in SCENES.items() for level in event.levels}
    for height in CHECKPOINT_HEIGHTS[1:]:
        worlds[f"checkpoint_height{height}"] = World(make_scene("checkpoint", height, seed))
    return worlds


def colourise_depth(depth: np.ndarray) -> np.ndarray:
    """Depth (uint16 mm) as a BGR picture over ``DEPTH_RANGE_MM``; holes (0) are black."""
    near, far = DEPTH_RANGE_MM
    scaled = np.clip((far - depth.astype(np.float32)) * (255.0 / (far - near)), 0, 255).astype(np.uint8)
    picture = cv2.applyColorMap(scaled, cv2.COLORMAP_JET)
    picture[depth == 0] = 0
    return picture


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("outdir", type=Path)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    args.outdir.mkdir(parents=True, exist_ok=True)
    renderer = Renderer(lab_camera(), seed=args.seed)
    for name, world in sample_scenes(args.seed).items():
        frame = renderer.render(world, SAMPLE_JOINTS, SAMPLE_GRIPPER_MM)
        cv2.imwrite(str(args.outdir / f"{name}_color.png"), frame.color)
        cv2.imwrite(str(args.outdir / f"{name}_depth.png"), colourise_depth(frame.depth))
        print(f"{name}: {len(frame.objects)} objects")
    return 0


if __name__ == "__main__":
    sys.exit(main())
