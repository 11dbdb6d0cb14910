"""One finding of ``armlab doctor``: what was checked, how it stands, what was found and how to fix it."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Check:
    """One finding: ``status`` is 'ok', 'warning' or 'problem'; ``fix`` says what to do about it."""

    name: str
    status: str
    detail: str
    fix: str = ""

    @property
    def ok(self) -> bool:
        return self.status != "problem"


def status_of(passed: bool) -> str:
    """'ok' for a passed check, 'problem' otherwise."""
    return "ok" if passed else "problem"
