"""The robustness margin of each comparison a predicate can use, for any array library.

Every function takes the two sides' values (NumPy or JAX arrays, or scalars) and uses only
operators, so one table serves the NumPy evaluator and, if it chooses, the JAX compiler.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ..errors import SpecError


def _at_least(lhs: Any, rhs: Any) -> Any:
    return lhs - rhs


def _at_most(lhs: Any, rhs: Any) -> Any:
    return rhs - lhs


def _equal(lhs: Any, rhs: Any) -> Any:
    # 0 - |a - b|, not -|a - b|: equality shows as 0, not -0 (it never holds robustly)
    return 0.0 - abs(lhs - rhs)


#: rel -> margin(lhs, rhs): positive exactly when the comparison holds strictly inside.
MARGINS: dict[str, Callable[[Any, Any], Any]] = {
    ">": _at_least,
    ">=": _at_least,
    "<": _at_most,
    "<=": _at_most,
    "==": _equal,
}


def margin_of(rel: str) -> Callable[[Any, Any], Any]:
    """The margin function of comparison ``rel``; SpecError for one this table lacks."""
    try:
        return MARGINS[rel]
    except KeyError:
        known = ", ".join(MARGINS)
        raise SpecError(f"unknown comparison '{rel}'; known: {known}") from None
