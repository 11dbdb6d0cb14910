"""Measure how real stations look to their cameras and write the looks the simulator draws from.

For every frame folder of the corpus with colour (default ``../shared/real`` beside the repository): calibrate it
on the default board (``armlab.vision.calibration``), white-balance it by its board (``color_balance``) and
measure it (``armlab.vision.look_measurement``): the board's cells, grid lines and the table beside it; the light
(white-balance gains, gradient, vignette, colour noise); the labelled top faces (``truth.json``) raw and
balanced; the depth's noise, holes, tilt and offset, and along the edges of blocks standing alone its
registration toward the image centre, edge ramp and hole band. Prints a table per frame and the ranges, and
writes them with every face and each block colour's distribution to ``resources/sim/station_looks.json``
(numbers only: no image leaves the corpus). A frame without colour or whose calibration fails is skipped, saying
why. Re-running on the same corpus writes the same file.

usage: python tools/measure_station_looks.py [--corpus DIR] [--out FILE]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from armlab.board import DEFAULT_BOARD
from armlab.errors import ArmLabError
from armlab.files import write_json_atomic
from armlab.vision.color_balance import BOARD_GREY
from armlab.vision.look_measurement import (
    LOOKS_FORMAT,
    LOOKS_PATH,
    LOOKS_VERSION,
    color_distributions,
    face_row,
    frame_row,
    measure_folder,
    ranges,
)

DEFAULT_CORPUS = Path(__file__).resolve().parents[1].parent / "shared" / "real"
ABOUT = ("How real stations' cameras see the board, blocks and depth, measured on real RealSense frames by "
         "armlab.vision.look_measurement (tools/measure_station_looks.py); the simulator draws station looks from the "
         "frames' values (armlab.hardware.sim.station_look). Colours are 8-bit BGR as the camera saw them; a face's "
         "'balanced_bgr' is white-balanced by its frame's board (the detector's colour space), its 'local_bgr' "
         "against the board's cells and light where it stands, both with the board at 'balanced_grey'; "
         "'block_colors' holds each colour's distribution of 'local_bgr'. Lengths in mm, image distances in px, "
         "shares as fractions; null where a frame could not show a value.")
COLUMNS = (
    ("cells BGR", lambda r: "{:.0f} {:.0f} {:.0f}".format(*r["board"]["cell_bgr"])),
    ("±", lambda r: f"{r['board']['cell_spread']:.1f}"),
    ("lines BGR", lambda r: "{:.0f} {:.0f} {:.0f}".format(*r["board"]["line_bgr"])),
    ("mm", lambda r: f"{r['board']['line_width_mm']:.2f}"),
    ("mottle", lambda r: f"{r['board']['mottle']:.3f}/{r['board']['mottle_correlation_px']:.0f}"),
    ("table BGR", lambda r: "{:.0f} {:.0f} {:.0f}".format(*r["table"]["bgr"])),
    ("grain", lambda r: f"{r['table']['grain']:.2f}"),
    ("z mm", lambda r: f"{r['table']['z_mm']:.0f}"),
    ("gains", lambda r: "{:.2f} {:.2f} {:.2f}".format(*r["lighting"]["balance_gains"])),
    ("gradient", lambda r: "{:+.2f} {:+.2f}".format(*r["lighting"]["gradient"])),
    ("vign", lambda r: f"{r['lighting']['vignette']:.2f}"),
    ("noise", lambda r: f"{r['lighting']['color_noise']:.2f}"),
    ("faces", lambda r: f"{r['faces']['count']}"),
    ("spread", lambda r: _optional(r["faces"]["spread"], "{:.3f}")),
    ("texture", lambda r: _optional(r["faces"]["texture_correlation_px"], "{:.1f}")),
    ("highlight", lambda r: _optional(r["faces"]["highlight"], "{:.3f}")),
    ("side", lambda r: _optional(r["faces"]["side_ratio"], "{:.2f}")),
    ("depth σ", lambda r: f"{r['depth']['noise_mm']:.2f}/{r['depth']['noise_correlation_px']:.1f}"),
    ("holes", lambda r: f"{r['depth']['hole_fraction']:.4f}"),
    ("tilt °", lambda r: "{:+.2f} {:+.2f}".format(*r["depth"]["tilt_deg"])),
    ("offset", lambda r: f"{r['depth']['offset_mm']:+.1f}"),
    ("reg", lambda r: _optional(r["depth"]["registration_share"], "{:.3f}")),
    ("ramp", lambda r: _optional(r["depth"]["edge_ramp_px"], "{:.1f}")),
    ("edge holes", lambda r: _optional(r["depth"]["edge_holes_px"], "{:.2f}")),
)


def _optional(value, pattern: str) -> str:
    return "—" if value is None else pattern.format(value)


def print_table(rows: list[dict]) -> None:
    cells = [[name for name, _ in COLUMNS]] + [[show(r) for _, show in COLUMNS] for r in rows]
    widths = [max(len(c[i]) for c in cells) for i in range(len(COLUMNS))]
    names = ["frame"] + [r["name"] for r in rows]
    width = max(len(n) for n in names)
    for name, line in zip(names, cells, strict=True):
        print(f"{name:{width}s}  " + "  ".join(f"{c:>{w}s}" for c, w in zip(line, widths, strict=True)))


def print_ranges(summary: dict, colors: dict) -> None:
    print("\nranges over frames (min … max, mean ± σ):")
    for key, r in summary.items():
        if key == "board.line_segments":
            continue
        low, high, mean, spread = (r[k] for k in ("min", "max", "mean", "spread"))
        if isinstance(low, list):
            text = " / ".join(f"{a:.3g} … {b:.3g} ({m:.3g} ± {s:.2g})" for a, b, m, s in zip(low, high, mean, spread,
                                                                                             strict=True))
        else:
            text = f"{low:.3g} … {high:.3g} ({mean:.3g} ± {spread:.2g})"
        print(f"  {key:28s} {text}   [{r['frames']} frames]")
    print("\nblock top faces, locally balanced BGR (mean; min … max), raw mean, spread and highlight within a face:")
    for name, c in colors.items():
        mean = " ".join(f"{v:.0f}" for v in c["mean"])
        box = " / ".join(f"{a:.0f}…{b:.0f}" for a, b in zip(c["min"], c["max"], strict=True))
        raw = " ".join(f"{v:.0f}" for v in c["raw_mean"])
        print(f"  {name:7s} {c['faces']:2d} faces  {mean:12s} ({box})  raw {raw:12s}  spread {c['spread']:.3f}  "
              f"highlight {c['highlight']:.3f}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--corpus", type=Path, default=DEFAULT_CORPUS, help="folder of real frame folders")
    parser.add_argument("--out", type=Path, default=LOOKS_PATH, help="where the looks are written")
    args = parser.parse_args(argv)
    if not args.corpus.is_dir():
        print(f"no real-frame corpus at {args.corpus}; give one with --corpus DIR")
        return 2
    looks, skipped = [], {}
    for folder in sorted(p for p in args.corpus.iterdir() if p.is_dir()):
        if not (folder / "color.png").exists():
            skipped[folder.name] = "no colour image: a depth-only frame cannot be calibrated from its tags"
            continue
        try:
            looks.append(measure_folder(folder, DEFAULT_BOARD))
        except ArmLabError as error:
            skipped[folder.name] = f"not measured: {error}"
    if not looks:
        print(f"no frame of {args.corpus} could be measured: {skipped}")
        return 1
    rows = [frame_row(look) for look in looks]
    faces = [face_row(look.name, f) for look in looks for f in look.faces]
    summary, colors = ranges(rows), color_distributions(faces)
    print_table(rows)
    for name, why in skipped.items():
        print(f"{name}: skipped, {why}")
    print_ranges(summary, colors)
    write_json_atomic(args.out, {"format": LOOKS_FORMAT, "version": LOOKS_VERSION, "about": ABOUT,
                                 "balanced_grey": BOARD_GREY, "frames": rows, "skipped": skipped, "ranges": summary,
                                 "block_colors": colors, "faces": faces})
    print(f"\nwrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
