"""An event on the simulated workcell gives the same run however busy the computer is: simulated time waits for
every simulated thread, so the score, the status, the time taken and where every block ends up are the same to
the last bit with three CPU-bound processes beside it."""

import subprocess
import sys

from armlab.hardware.sim.scenes import make_scene
from armlab.station.station import build_simulated_station
from armlab.tasks.events import EVENTS, score
from armlab.tasks.session import start_up


def _run(tmp_path, name: str, level: int, seed: int) -> tuple:
    """(status, score points, simulated seconds, final poses of every object) of one run."""
    station = build_simulated_station(tmp_path, scene=make_scene(name, level, seed), seed=seed)
    try:
        station.machine.run("initialize", start_up(station), timeout=120.0)
        began = station.clock.now()
        status = station.machine.run(name, EVENTS[name].routine(station, level), timeout=300.0)
        elapsed = station.clock.now() - began
        world = station.workcell.world
        points = score(name, level, world.objects, elapsed, world.events).points
        poses = tuple((o.id, o.x, o.y, o.z, o.yaw, o.tilt) for o in world.objects)
    finally:
        station.close()
    return status, points, elapsed, poses


def test_the_same_event_and_seed_give_the_same_run_on_a_busy_machine(tmp_path):
    quiet = _run(tmp_path / "quiet", "pick_n_sort", 2, 5)
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(3)]
    try:
        busy = _run(tmp_path / "busy", "pick_n_sort", 2, 5)
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()
    assert quiet[1] == 200, quiet[0]
    assert busy == quiet
