"""Every event at its highest level (its hardest layout) on one seed, on the simulated workcell with the
realistic arm errors and camera, scored from the world's ground truth (full points inside the time limit; To the
sky's maximum is the arm's kinematic limit); and the ``armlab event`` command's JSON on a level 1. Every level
over 20 seeds is ``benchmarks/events.py``'s job.
"""

import json

import pytest

from armlab.cli.event import run_event
from armlab.cli.main import main
from armlab.tasks.events import EVENTS

CASES = [(name, max(event.levels)) for name, event in EVENTS.items()]


@pytest.mark.parametrize(("name", "level"), CASES)
def test_event_level_scores_full_points_in_time(name, level):
    result = run_event(name, level, seed=0)
    why = f"{result['failure']} {result['status']} {result['details']}"
    assert not result["failure"], why
    assert result["score"] == result["max_score"], why
    assert result["time_s"] <= result["time_limit_s"], why


def test_the_event_command_prints_the_score(capsys):
    assert main(["event", "pick_n_sort", "--level", "1", "--seed", "1", "--headless"]) == 0
    document = json.loads(capsys.readouterr().out)
    assert document["score"] == document["max_score"] == 100
    assert 0 < document["time_s"] < 180 and document["failure"] == "" and document["status"] == "finished"
