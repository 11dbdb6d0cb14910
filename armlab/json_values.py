"""Strict checks of the values inside the JSON files the station reads: a number is an int or a float (never a
bool or a string), finite and in its range; a flag is a bool; a name is one of its choices.

Each check returns the value in its Python type or raises ValueError naming the value (``what``) and what it
should be; loaders turn that into a BadFileError naming the file.
"""

from __future__ import annotations

import json
import math
from numbers import Integral, Real

from armlab.kinematics.geometry import JOINT_LOWER, JOINT_NAMES, JOINT_UPPER


def number(value, what: str, low: float = -math.inf, high: float = math.inf) -> float:
    """``value`` as a float: a finite int or float within ``low`` … ``high`` (inclusive)."""
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
        raise ValueError(f"{what} must be a finite number, not {_shown(value)}")
    if not low <= value <= high:
        raise ValueError(f"{what} is {value:g}; it must lie within {low:g} … {high:g}")
    return float(value)


def integer(value, what: str, low: float = -math.inf, high: float = math.inf) -> int:
    """``value`` as an int: a whole number (not a bool) within ``low`` … ``high`` (inclusive)."""
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise ValueError(f"{what} must be a whole number, not {_shown(value)}")
    if not low <= value <= high:
        raise ValueError(f"{what} is {value}; it must lie within {low:g} … {high:g}")
    return int(value)


def numbers(value, what: str, length: int | None = None) -> list[float]:
    """``value`` as a list of finite floats, of ``length`` items when given."""
    items = array(value, what, length)
    return [number(v, f"{what}[{i}]") for i, v in enumerate(items)]


def array(value, what: str, length: int | None = None) -> list:
    """``value`` itself, checked to be a JSON list or a tuple (of ``length`` items when given)."""
    if not isinstance(value, list | tuple):
        raise ValueError(f"{what} must be a list, not {_shown(value)}")
    if length is not None and len(value) != length:
        raise ValueError(f"{what} must hold {length} items, not {len(value)}")
    return value


def mapping(value, what: str) -> dict:
    """``value`` itself, checked to be a JSON object."""
    if not isinstance(value, dict):
        raise ValueError(f"{what} must be a JSON object, not {_shown(value)}")
    return value


def flag(value, what: str) -> bool:
    """``value`` itself, checked to be ``true`` or ``false``."""
    if not isinstance(value, bool):
        raise ValueError(f"{what} must be true or false, not {_shown(value)}")
    return value


def text(value, what: str) -> str:
    """``value`` itself, checked to be a string."""
    if not isinstance(value, str):
        raise ValueError(f"{what} must be a string, not {_shown(value)}")
    return value


def choice(value, choices, what: str):
    """``value`` itself, checked to be one of ``choices`` (strings or None)."""
    if isinstance(value, list | dict) or value not in choices:
        raise ValueError(f"{what} must be one of {', '.join(_shown(c) for c in choices)}; not {_shown(value)}")
    return value


def joint_angles(value, what: str, margin_rad: float = 0.0) -> tuple[float, ...]:
    """Five joint angles (rad, waist … wrist_rotate), each within its URDF limits widened by ``margin_rad``."""
    angles = numbers(value, what)
    if len(angles) != len(JOINT_NAMES):
        raise ValueError(f"{what} must be {len(JOINT_NAMES)} angles in rad ({', '.join(JOINT_NAMES)}), not "
                         f"{len(angles)}")
    for name, angle, low, high in zip(JOINT_NAMES, angles, JOINT_LOWER, JOINT_UPPER, strict=True):
        if not low - margin_rad <= angle <= high + margin_rad:
            raise ValueError(f"{what}: {name} {angle:g} rad lies outside its limits {low - margin_rad:.6g} … "
                             f"{high + margin_rad:.6g} rad")
    return tuple(angles)


def _shown(value) -> str:
    """A short rendering of a value for a one-line message."""
    shown = json.dumps(value, default=repr, ensure_ascii=False)
    return shown if len(shown) <= 40 else shown[:37] + "..."
