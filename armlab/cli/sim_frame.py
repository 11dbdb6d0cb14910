"""``armlab sim-frame OUT_DIR [--scene NAME[:LEVEL]] [--seed S] [--count N] [--camera-seed C] [--ideal-camera]``:
simulated frame folders with their ground truth, to score block detection on as on real frames (``armlab score``).

Writes N frame folders, one per scene seed S … S+N−1, named ``NAME_levelL_seedS``: the files "save frame"
writes (``frame_folder.save_frame``: color.png, depth.png, camera.json, joints.json), ``truth.json`` computed
from the world the frame was rendered from (``truth_labels.frame_truth``) and a SOURCE.md saying how it was
made. All frames share one camera, the lab camera posed by seed C (default: its fixed pose), with the arm asleep;
each frame's noise and station look (``StationLook.sample``; clean with ``--ideal-camera``) follow its scene
seed. OUT_DIR must be empty or new in an existing folder: the folders are written into a hidden folder beside
it, which becomes OUT_DIR only once every frame is written (and is removed on failure).
Prints one JSON document: the output folder and, per frame, its folder, seed and label counts.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from armlab.cli.output_paths import output_folder
from armlab.errors import ArmLabError
from armlab.files import write_folder_atomic
from armlab.json_output import print_json
from armlab.station.start_plan import parse_scene

DEFAULT_SCENE = "lab_mixed:1"


def folder_name(name: str, level: int, seed: int) -> str:
    return f"{name}_level{level}_seed{seed}"


def _check_target(out: Path) -> None:
    output_folder(out, "OUT_DIR")
    if out.is_dir() and any(out.iterdir()):
        raise ArmLabError(f"{out} is not empty; give a new or empty folder (nothing was written)")


def _source_text(folder: str, name: str, level: int, seed: int, camera_seed: int | None, ideal_camera: bool,
                 result, truth) -> str:
    from collections import Counter

    from armlab import __version__

    kinds = Counter(o.kind for o in result.objects)
    camera = "the lab camera's fixed pose" if camera_seed is None else f"the lab camera with pose seed {camera_seed}"
    K = result.K
    cubes = sum(p.scored_cube for p in truth.pieces)
    return "\n".join([
        f"# {folder} — simulated frame (not a real capture)",
        "",
        f"- Made by ArmLab Station {__version__} (`armlab sim-frame`) with its simulator's renderer: no real pixels.",
        f"- Scene: `{name}` level {level}, seed {seed} (`make_scene({name!r}, {level}, {seed})`), "
        f"{len(result.objects)} objects: " + ", ".join(f"{n} × {k}" for k, n in sorted(kinds.items())) + ".",
        f"- Camera: {camera}; K fx {K[0, 0]:.1f}, fy {K[1, 1]:.1f}, cx {K[0, 2]:.1f}, cy {K[1, 2]:.1f}, distortion "
        f"{[round(float(d), 5) for d in result.distortion]}; noise seed {seed}.",
        "- Look: the simulator's clean rendering (`--ideal-camera`)." if ideal_camera else
        f"- Look: a real station's board, light, block colours and depth artefacts, `StationLook.sample({seed})`.",
        "- Arm: asleep; joints.json holds its joint angles (rad) and the gripper opening (mm).",
        f"- truth.json: computed from the simulated world, not by hand (see its labeller_notes): "
        f"{len(truth.pieces)} pieces, {cubes} of them six-colour cubes; calibration_ok {truth.calibration_ok}.",
        "",
    ])


def write_sim_frames(out_dir, name: str = "lab_mixed", level: int = 1, seed: int = 0, count: int = 1,
                     camera_seed: int | None = None, ideal_camera: bool = False) -> list[dict]:
    """Write ``count`` simulated frame folders into the new or empty ``out_dir`` (module docstring); returns a
    summary per frame. Raises ArmLabError (nothing written) for a bad scene, count or folder."""
    from armlab.hardware.frame_folder import save_frame
    from armlab.hardware.sim.frames import simulated_frame
    from armlab.hardware.sim.scenes import make_scene
    from armlab.hardware.sim.station_look import StationLook
    from armlab.hardware.sim.truth_labels import frame_truth
    from armlab.vision.truth import save_truth

    out = Path(out_dir)
    if count < 1:
        raise ArmLabError(f"--count {count}: give at least one frame")
    _check_target(out)
    seeds = range(seed, seed + count)
    try:
        scenes = [make_scene(name, level, s) for s in seeds]
    except ValueError as error:
        raise ArmLabError(f"--scene {name}:{level}: {error}") from None
    summary = []
    try:
        with write_folder_atomic(out, only_into_empty=True) as staging:
            for s, objects in zip(seeds, scenes, strict=True):
                look = StationLook.ideal() if ideal_camera else None
                frame, result = simulated_frame(objects, camera_seed=camera_seed, seed=s, look=look)
                truth = frame_truth(result)
                sub = folder_name(name, level, s)
                save_frame(frame, staging / sub)
                save_truth(staging / sub, truth)
                (staging / sub / "SOURCE.md").write_text(_source_text(sub, name, level, s, camera_seed,
                                                                      ideal_camera, result, truth))
                summary.append({"folder": str(out / sub), "seed": s, "pieces": len(truth.pieces),
                                "cubes": sum(p.scored_cube for p in truth.pieces),
                                "calibration_ok": truth.calibration_ok})
    except OSError as error:
        raise ArmLabError(f"cannot write the frames into {out} ({error.strerror or error}); nothing was left "
                          "there") from None
    return summary


def run_sim_frame(args: argparse.Namespace) -> int:
    """Handler of ``armlab sim-frame``; ArmLabError propagates to the caller's one-line message."""
    name, level = parse_scene(args.scene)
    frames = write_sim_frames(args.out_dir, name, level, args.seed, args.count, args.camera_seed, args.ideal_camera)
    return print_json({"out_dir": str(args.out_dir), "scene": name, "level": level, "frames": frames})


def add_sim_frame_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``sim-frame`` subcommand to an ``argparse`` subparsers object."""
    parser = subparsers.add_parser("sim-frame", help="simulated frame folders with their truth.json, for armlab score")
    parser.add_argument("out_dir", metavar="OUT_DIR", help="new or empty folder for the frame folders")
    parser.add_argument("--scene", default=DEFAULT_SCENE, metavar="NAME[:LEVEL]",
                        help=f"scene, e.g. lab_blocks:2, lab_stacks:3 or pick_n_sort:1 (default {DEFAULT_SCENE})")
    parser.add_argument("--seed", type=int, default=0, help="scene seed of the first frame (default 0)")
    parser.add_argument("--count", type=int, default=1, help="how many frames, seeds S, S+1, … (default 1)")
    parser.add_argument("--camera-seed", type=int, help="pose seed of the lab camera (default: its fixed pose)")
    parser.add_argument("--ideal-camera", action="store_true",
                        help="clean rendering instead of a real station's look (for debugging)")
    parser.set_defaults(handler=run_sim_frame)
    return parser
