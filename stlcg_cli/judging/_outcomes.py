"""A plan's worst case per named formula and for the spec, as report outcomes.

``verify`` and ``falsify`` evaluate the exact robustness of every named formula and of the
spec at many chi; this module picks, for each, the chi where it is lowest, finds where along
the trace it is lowest there (for the failures) and locates the formula in the mission file.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..io import finite_or_none
from ..mission.positions import MissionLocations, mission_locations
from ..mission.spaces import Theta
from ..reports.outcomes import ConstraintOutcome, Outcome, format_value
from ._planfile import LoadedPlan
from ._worst import lowest_times


def plan_locations(loaded: LoadedPlan) -> MissionLocations:
    """The positions of the embedded mission's formulas, in the mission file it came from.

    The embedded text is the mission file's text, so its lines and columns are the file's; the
    file is the one named in the plan (None if the plan does not name one).
    """
    source = loaded.document.get("mission", {}).get("source")
    return mission_locations(loaded.mission.text, source if isinstance(source, str) else None)


def worst_outcomes(
    loaded: LoadedPlan,
    theta: Theta,
    names: Sequence[str],
    chis: np.ndarray,
    spec_rho: np.ndarray,
    formula_rho: np.ndarray,
    *,
    how: str,
) -> list[Outcome]:
    """One outcome per named formula (columns of ``formula_rho``) and one for the spec.

    ``chis`` (K, n_chi) are the evaluated parameters, ``spec_rho`` (K,) and ``formula_rho``
    (K, n_formulas) their exact robustness. A formula passes when its worst value is > 0.
    """
    mission = loaded.mission
    items: list[tuple[str | None, int, float]] = []
    for j, name in enumerate(mission.formulas):
        column = formula_rho[:, j]
        k = int(np.argmin(column))
        items.append((name, k, float(column[k])))
    k = int(np.argmin(spec_rho))
    items.append((None, k, float(spec_rho[k])))
    failing = [(name, chis[k]) for name, k, value in items if not value > 0]
    times = iter(lowest_times(mission, theta, failing))
    out: list[Outcome] = []
    for label, k, value in items:
        passed = value > 0
        time, step = (None, None) if passed else next(times)
        out.append(Outcome(label, value, passed, chi=dict(zip(names, chis[k].tolist())),
                           time=time, step=step, how=how))
    return out


def outcomes_document(outcomes: Sequence[Outcome]) -> dict[str, Any]:
    """Plain JSON data: the worst robustness, its verdict, chi and time for each formula."""

    def one(o: Outcome) -> dict[str, Any]:
        return {"robustness": None if o.robustness is None else finite_or_none(o.robustness),
                "satisfied": o.passed, "chi": o.chi, "time": o.time, "step": o.step}

    spec = [o for o in outcomes if o.name is None]
    return {"spec": one(spec[0]) if spec else None,
            "formulas": {o.name: one(o) for o in outcomes if o.name is not None}}


def verdicts(values: Mapping[str, float]) -> dict[str, dict[str, Any]]:
    """{name: {"robustness": value, "satisfied": value > 0}} for a table of robustness values."""
    return {k: verdict(v) for k, v in values.items()}


def verdict(value: float) -> dict[str, Any]:
    """{"robustness": value (None if not finite), "satisfied": value > 0}."""
    return {"robustness": finite_or_none(value), "satisfied": bool(value > 0)}


def certify_outcomes(doc: Mapping[str, Any]) -> list[Outcome]:
    """Outcomes of a certify document: each named formula's lower bound, and the verdict.

    A named formula passes when its lower bound on the worst box is > 0 (``not-proved``
    otherwise); the spec passes only when certified, and fails ``violated`` (with the
    counterexample) or ``inconclusive`` (with the chi of the lowest upper bound found).
    """
    how = (f"sound bounds over the whole chi box: {doc['boxes']} boxes in "
           f"{doc['seconds']:.1f} s ({doc['method']} bounds, stopped: {doc['stop']})")
    out = [
        Outcome(name, lower, lower is not None and lower > 0, kind="not-proved",
                quantity="lower bound", how=how)
        for name, lower in doc["formulas_lower"].items()
    ]
    verdict_ = doc["verdict"]
    lim = doc["limiting"]
    extra = [f"lower bound {format_value(doc['lower'])}, upper bound "
             f"{format_value(doc['upper'])}, gap {format_value(doc['gap'])}"]
    if lim.get("predicate"):
        inside = f" in formula '{lim['formula']}'" if lim.get("formula") else ""
        extra.append(f"limited by '{lim['predicate']}'{inside}")
    chi = doc["counterexample"] if verdict_ == "violated" else doc.get("upper_chi")
    out.append(Outcome(
        None, doc["lower"], verdict_ == "certified", chi=chi,
        time=lim.get("time") if lim.get("predicate") else None,
        step=lim.get("step") if lim.get("predicate") else None,
        kind=verdict_, quantity="lower bound", how=how, extra=tuple(extra),
    ))
    return out


def constraint_outcomes(
    loaded: LoadedPlan, found: Mapping[str, Mapping[str, Any]], *, how: str = ""
) -> list[ConstraintOutcome]:
    """One outcome per hard constraint from a constraints block of falsify's or the plan
    file's form (name -> worst_margin, satisfied, chi, time, step), placed at the constraint
    in the mission file."""
    source = loaded.document.get("mission", {}).get("source")
    out = []
    for name, c in loaded.mission.constraints.items():
        row = found.get(name)
        if row is None:
            continue
        out.append(ConstraintOutcome(
            name, row.get("worst_margin"), bool(row.get("satisfied")), chi=row.get("chi"),
            time=None if row.get("satisfied") else row.get("time"),
            step=None if row.get("satisfied") else row.get("step"), how=how,
            file=source if isinstance(source, str) else None, line=c.line, column=c.column))
    return out


def certify_constraint_outcomes(
    loaded: LoadedPlan, doc: Mapping[str, Any]
) -> list[ConstraintOutcome]:
    """One outcome per hard constraint of a certify document: certified when its margin's
    lower bound over the whole box is >= 0."""
    source = loaded.document.get("mission", {}).get("source")
    out = []
    for name, c in loaded.mission.constraints.items():
        row = doc.get("constraints", {}).get(name)
        if row is None:
            continue
        verdict_ = str(row["verdict"])
        out.append(ConstraintOutcome(
            name, row.get("lower"), verdict_ == "certified",
            chi=row.get("upper_chi") if verdict_ != "certified" else None, kind=verdict_,
            quantity="margin lower bound",
            how=f"sound bounds over the whole chi box: {row.get('boxes')} boxes "
                f"(stopped: {row.get('stop')})",
            file=source if isinstance(source, str) else None, line=c.line, column=c.column))
    return out
