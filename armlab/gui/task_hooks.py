"""Where the window finds the routines of ``armlab.tasks`` (teach-and-repeat, click-to-grab, the events).

Each is looked up when its button is pressed; a routine that is not installed (or fails to import) raises
``Unavailable`` with a plain message, so the rest of the station works without it.
"""

from __future__ import annotations

import importlib
import logging

from armlab.errors import ArmLabError

log = logging.getLogger(__name__)

EVENTS = (
    ("Pick 'n sort", "pick_n_sort"),
    ("Pick 'n stack", "pick_n_stack"),
    ("Line 'em up", "line_em_up"),
    ("Stack 'em high", "stack_em_high"),
    ("To the sky", "to_the_sky"),
    ("Sort 'n stack", "sort_n_stack"),
)
"""(button caption, state name) of each competition event."""
LEVELS = (1, 2, 3)


class Unavailable(ArmLabError):
    """The routine behind a button is not part of this installation."""


def task_module(name: str, what: str):
    """``armlab.tasks.<name>``, or Unavailable saying that ``what`` cannot run."""
    try:
        return importlib.import_module(f"armlab.tasks.{name}")
    except ImportError as error:
        log.info("armlab.tasks.%s cannot be imported: %s", name, error)
        raise Unavailable(f"{what} is not available in this installation (armlab.tasks.{name}: {error})") from None


def task_attribute(module: str, name: str, what: str):
    """``armlab.tasks.<module>.<name>`` (a routine, a class, a registry), or Unavailable."""
    found = getattr(task_module(module, what), name, None)
    if found is None:
        raise Unavailable(f"{what} is not available in this installation (armlab.tasks.{module} has no {name})")
    return found


def event_routine(station, name: str, caption: str, level: int):
    """(routine, status message) of competition event ``name`` at ``level`` from ``armlab.tasks.events``."""
    event = task_attribute("events", "EVENTS", caption).get(name)
    if event is None:
        raise Unavailable(f"{caption} is not available in this installation (no event {name!r})")
    if level not in event.levels:
        levels = ", ".join(str(n) for n in event.levels)
        raise ArmLabError(f"{event.title} has level {levels} only; choose another level")
    return event.routine(station, level), f"{event.title} level {level} (time limit {event.time_limit_s:.0f} s)…"
