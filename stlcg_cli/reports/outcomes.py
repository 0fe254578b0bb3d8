"""Cases from what the commands found: one per named formula and one for the spec, or errors."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

from ..errors import SpecError
from .cases import ERROR, FAILED, PASSED, Case

#: The case name of the spec itself (named formulas keep their names).
SPEC_CASE = "spec"

_VERBS = {"violated": "is violated", "not-proved": "is not proved",
          "inconclusive": "is not decided (inconclusive)"}


@dataclass(frozen=True)
class Outcome:
    """The worst found for one formula (``name`` None: the spec).

    ``robustness`` is the worst value seen (or a lower bound, for certify), ``chi`` the
    exogenous parameters where it was seen and ``time`` / ``step`` where along the trace the
    formula's robustness is lowest there. ``passed`` decides the case; ``kind`` names a failure
    (``violated``, ``not-proved``, ``inconclusive``); ``how`` says how it was found.
    """

    name: str | None
    robustness: float | None
    passed: bool
    chi: Mapping[str, float] | None = None
    time: float | None = None
    step: int | None = None
    kind: str = "violated"
    how: str = ""
    quantity: str = "robustness"
    extra: Sequence[str] = field(default_factory=tuple)


class Locator(Protocol):
    """Anything with ``locate(name)`` giving a file, line and column (a mission's formulas)."""

    def locate(self, name: str | None, line: int = 1, column: int = 1) -> Any: ...


def format_value(x: float | None) -> str:
    """A robustness for messages: 6 significant digits, inf spelt out, None as n/a."""
    if x is None:
        return "n/a"
    if math.isinf(x) or math.isnan(x):
        return str(x)
    return f"{x:.6g}"


def format_chi(chi: Mapping[str, float], limit: int = 12) -> str:
    """``px=1, py=2, ...`` (the first ``limit`` components)."""
    items = list(chi.items())
    text = ", ".join(f"{k}={v:.6g}" for k, v in items[:limit])
    return text + (f", ... ({len(items)} in all)" if len(items) > limit else "")


def outcome_case(outcome: Outcome, classname: str, locator: Locator | None = None) -> Case:
    """The test case of one outcome, placed at its formula in the mission file when known."""
    name = SPEC_CASE if outcome.name is None else outcome.name
    label = "the spec" if outcome.name is None else f"formula '{outcome.name}'"
    value = f"{outcome.quantity} {format_value(outcome.robustness)}"
    where = locator.locate(outcome.name) if locator is not None else None
    file = where.file if where else None
    line = where.line if where else None
    column = where.column if where else None
    if outcome.passed:
        return Case(name, classname, PASSED, message=f"{label}: {value}", file=file, line=line,
                    column=column)
    verb = _VERBS.get(outcome.kind, outcome.kind)
    parts = [f"{label} {verb}: {value}"]
    if outcome.chi is not None:
        parts.append(f"at chi {format_chi(outcome.chi)}")
    if outcome.time is not None:
        step = f", step {outcome.step}" if outcome.step is not None else ""
        parts.append(f"lowest at t = {outcome.time:g} s{step}")
    message = "; ".join(parts)
    details = "\n".join([message, *([outcome.how] if outcome.how else []), *outcome.extra])
    return Case(name, classname, FAILED, message=message, details=details, kind=outcome.kind,
                file=file, line=line, column=column)


def outcome_cases(
    outcomes: Sequence[Outcome], classname: str, locator: Locator | None = None
) -> list[Case]:
    """One case per outcome, in order."""
    return [outcome_case(o, classname, locator) for o in outcomes]


def error_case(error: SpecError, name: str, classname: str, *, file: str | None = None) -> Case:
    """A case for input that could not be checked, at the error's file, line and column."""
    return Case(
        name,
        classname,
        ERROR,
        message=error.message,
        details=str(error),
        kind="spec-error",
        file=error.source or file,
        line=error.line,
        column=error.column,
    )


@dataclass(frozen=True)
class ConstraintOutcome:
    """The worst found for one hard constraint: its margin (a lower bound, for certify), where
    it was seen, and where the constraint is written (``file``, ``line``, ``column``)."""

    name: str
    margin: float | None
    passed: bool
    chi: Mapping[str, float] | None = None
    time: float | None = None
    step: int | None = None
    kind: str = "violated"
    quantity: str = "margin"
    how: str = ""
    file: str | None = None
    line: int | None = None
    column: int | None = None


def constraint_case(outcome: ConstraintOutcome, classname: str) -> Case:
    """The test case of one hard constraint, named ``constraint NAME``."""
    name = f"constraint {outcome.name}"
    value = f"{outcome.quantity} {format_value(outcome.margin)}"
    label = f"hard constraint '{outcome.name}'"
    file, line, column = outcome.file, outcome.line, outcome.column
    if outcome.passed:
        return Case(name, classname, PASSED, message=f"{label} holds: {value}", file=file,
                    line=line, column=column)
    verb = _VERBS.get(outcome.kind, outcome.kind)
    parts = [f"{label} {verb}: {value}"]
    if outcome.chi:
        parts.append(f"at chi {format_chi(outcome.chi)}")
    if outcome.time is not None:
        step = f", step {outcome.step}" if outcome.step is not None else ""
        parts.append(f"lowest at t = {outcome.time:g} s{step}")
    message = "; ".join(parts)
    details = "\n".join([message, *([outcome.how] if outcome.how else [])])
    return Case(name, classname, FAILED, message=message, details=details, kind=outcome.kind,
                file=file, line=line, column=column)
