"""``armlab event NAME --level L --seed S [--headless] [--ideal-camera] [--speed FACTOR]``: run a competition
event on the simulated workcell and print JSON with the score, the maximum, the time in simulated seconds, how the
run ended ("finished" or why not) and any failure. The camera shows a real station's look drawn by the seed;
``--ideal-camera`` renders it cleanly instead. In the window, ``--speed`` simulated seconds pass per real second
(default 1: real time) and the event panel shows the event ready to start; without a display it runs headless.

Headless, the workcell's simulated time runs as fast as the computer goes and the run depends only on the event,
level and seed: the same command gives the same result on any computer, however busy.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile

from armlab.cli.arguments import positive_number
from armlab.errors import ArmLabError
from armlab.hardware.sim.scenes import make_scene
from armlab.json_output import print_json
from armlab.station.station import build_simulated_station
from armlab.tasks.event_record import ending, result_document, truth_score
from armlab.tasks.events import EVENTS
from armlab.tasks.session import start_up


def check_event(name: str, level: int) -> None:
    """Raise ArmLabError unless ``name`` is an event and ``level`` one of its levels."""
    if name not in EVENTS:
        raise ArmLabError(f"unknown event {name!r}; choose one of {', '.join(EVENTS)}")
    levels = EVENTS[name].levels
    if level not in levels:
        raise ArmLabError(f"event {name} has level{'s' if len(levels) > 1 else ''} "
                          f"{', '.join(map(str, levels))}, not {level}; choose --level from them")


def run_event(name: str, level: int, seed: int, data_dir=None, ideal_camera: bool = False) -> dict:
    """Run one event headless on a fresh simulated workcell (its camera a real station's look drawn by ``seed``,
    or clean with ``ideal_camera``); returns the result document. Raises ArmLabError for an unknown event or
    level (``check_event``)."""
    check_event(name, level)
    event = EVENTS[name]
    with tempfile.TemporaryDirectory() as scratch:
        station = build_simulated_station(data_dir or scratch, scene=make_scene(name, level, seed), seed=seed,
                                          ideal_camera=ideal_camera)
        try:
            machine = station.machine
            message = machine.run("initialize", start_up(station), timeout=120.0)
            failure = status = "" if machine.outcome.ok else message
            elapsed = 0.0
            if not failure:
                start = station.clock.now()
                message = machine.run(name, event.routine(station, level), timeout=event.time_limit_s * 1.5,
                                      title=event.title)
                elapsed = station.clock.now() - start
                failure = message if machine.outcome.error is not None else ""
                status = ending(machine.outcome, elapsed, event.time_limit_s)
            result = truth_score(station.workcell.world, name, level).measure(elapsed)
        finally:
            station.close()
    return result_document(name, level, seed, result, elapsed, status, failure, message)


def _open_window(args) -> int | None:
    """Show the run in the station window if this installation has one; None when it has not."""
    try:
        from armlab.gui import startup
    except ImportError as error:
        print(f"armlab: no station window ({error}); running headless", file=sys.stderr)
        return None
    if startup.display_problem(os.environ, sys.platform):
        print("armlab: no display to open the station window on; running headless", file=sys.stderr)
        return None
    print(f"armlab: the window opens with {EVENTS[args.name].title} level {args.level} ready; press Start in its "
          "panel", file=sys.stderr)
    event = f"{args.name}:{args.level}"
    window_args = argparse.Namespace(sim=True, port=None, camera=None, scene=event, event=event, seed=args.seed,
                                     data_dir=None, board=None, ideal_camera=args.ideal_camera, pace=args.speed,
                                     screenshot=None, size=None, view=None)
    return startup.run(window_args)


def _handle(args) -> int:
    check_event(args.name, args.level)
    if not args.headless:
        status = _open_window(args)
        if status is not None:
            return status
    document = run_event(args.name, args.level, args.seed, ideal_camera=args.ideal_camera)
    print_json(document)
    return 0 if not document["failure"] else 1


def add_event_parser(subparsers) -> None:
    """Register the ``event`` command."""
    parser = subparsers.add_parser("event", help="run a competition event on the simulated workcell")
    parser.add_argument("name", choices=sorted(EVENTS))
    parser.add_argument("--level", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--headless", action="store_true", help="no window: print the result only")
    parser.add_argument("--speed", type=positive_number, default=1.0, metavar="FACTOR",
                        help="simulated seconds per real second in the window (default 1; headless runs as fast "
                             "as it goes)")
    parser.add_argument("--ideal-camera", action="store_true",
                        help="clean simulated camera instead of a real station's look (for debugging)")
    parser.set_defaults(handler=_handle)
