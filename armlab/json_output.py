"""JSON a command prints or writes: strict JSON only, so a number that is not finite (NaN, ±inf) never leaves
the program — a value that was not measured is ``null`` (``finite_or_none``), anything else is refused."""

from __future__ import annotations

import json
import math
import sys

from armlab.errors import ArmLabError


def finite_or_none(value) -> float | None:
    """``value`` as a float, or None (JSON ``null``) when it is not a finite number (e.g. not measured: NaN)."""
    value = float(value)
    return value if math.isfinite(value) else None


def _non_finite_field(document, where: str = "") -> str | None:
    """Where the first non-finite number in ``document`` is (``blocks[2].z``), or None."""
    if isinstance(document, float):
        return None if math.isfinite(document) else where or "the value"
    if isinstance(document, dict):
        items = ((f"{where}.{key}" if where else str(key), value) for key, value in document.items())
    elif isinstance(document, list | tuple):
        items = ((f"{where}[{i}]", value) for i, value in enumerate(document))
    else:
        return None
    for place, value in items:
        found = _non_finite_field(value, place)
        if found:
            return found
    return None


def json_text(document) -> str:
    """``document`` as indented strict JSON (with a final newline); ArmLabError naming the field if a number in
    it is not finite."""
    try:
        return json.dumps(document, indent=2, allow_nan=False) + "\n"
    except ValueError:
        field = _non_finite_field(document)
        if field is None:
            raise
        raise ArmLabError(f"the result's {field} is not a finite number, so nothing was printed or written; "
                          "check the inputs it was computed from") from None


def print_json(document) -> int:
    """Print ``document`` on stdout as strict JSON (all of it or, on ArmLabError, nothing); returns exit status 0."""
    sys.stdout.write(json_text(document))
    return 0
