"""Time units of interval bounds (``F[0, 500ms]``): the known units, and checked conversion."""

from __future__ import annotations

from collections.abc import Callable

from ..errors import SpecError, did_you_mean
from . import ast

#: Time units of interval bounds, as rtamt writes them, in seconds (a bare number is seconds).
TIME_UNITS: dict[str, float] = {"ms": 1e-3, "s": 1.0, "min": 60.0, "h": 3600.0}

#: Spellings people reach for, and the unit they mean.
_UNIT_ALIASES = {
    "sec": "s", "secs": "s", "second": "s", "seconds": "s",
    "msec": "ms", "msecs": "ms", "millisecond": "ms", "milliseconds": "ms",
    "m": "min", "mins": "min", "minute": "min", "minutes": "min",
    "hr": "h", "hrs": "h", "hour": "h", "hours": "h",
}


def check_unit(
    unit: str, span: ast.Span, error: Callable[[str, ast.Span | None], SpecError]
) -> None:
    """A located SpecError (with a suggestion) for an unknown time unit."""
    if unit in TIME_UNITS:
        return
    alias = _UNIT_ALIASES.get(unit) or _UNIT_ALIASES.get(unit.lower())
    hint = f" (did you mean '{alias}'?)" if alias else did_you_mean(unit, list(TIME_UNITS))
    raise error(
        f"unknown time unit '{unit}'{hint}; interval bounds take ms, s, min or h "
        "(a bare number is seconds)",
        span,
    )


def to_seconds(value: float, unit: str) -> float:
    """``value`` in a known ``unit`` converted to seconds (ms divides: 100ms is exactly 0.1)."""
    return value / 1000.0 if unit == "ms" else value * TIME_UNITS[unit]
