"""Judging a finished plan with the falsifier: the worst chi it can find, and why it fails.

``falsify_plan`` runs the adversary (box corners, a Latin hypercube, gradient-based local
searches) against a plan read from its file and returns the worst case for the spec, each
named formula at that chi and each hard constraint's worst margin; ``falsify_document`` is
the JSON report. Nothing is proved beyond the chi evaluated (see ``certify_plan`` for that).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import SpecError
from ..limits import check_count, check_seed
from ..mission.spaces import Theta, theta_arrays
from ..problem import Falsifier, FalsifyResult, FalsifySettings
from ..reports.outcomes import Outcome
from ..verdicts import Verdict, verdict_of
from ._outcomes import outcomes_document, verdict, verdicts, worst_outcomes
from ._planfile import LoadedPlan, constraints_document
from ._verify import plan_smoothing


@dataclass(frozen=True)
class FalsifyReport:
    """What ``falsify_plan`` found: the falsifier's result, the chi component names, the worst
    case per formula and for the spec, and the settings and seed it ran with."""

    mission: str
    names: tuple[str, ...]
    formula_names: tuple[str, ...]
    result: FalsifyResult
    worst: tuple[Outcome, ...]
    constraints: dict[str, Any]  # per constraint, as ``constraints_document``
    settings: FalsifySettings
    seed: int

    @property
    def verdict(self) -> Verdict:
        """Violated if the falsifier broke the spec or a constraint, else satisfied."""
        return verdict_of(self.result.robust)


def check_falsify_options(budget: int, restarts: int, iterations: int, seed: int) -> None:
    """SpecError (exit 2) for a search budget or seed out of range, before any work."""
    for name, value in (("budget", budget), ("restarts", restarts), ("iterations", iterations)):
        if value < 1:
            raise SpecError(f"--{name} must be at least 1, got {value}")
        check_count(name, value, option=f"--{name}")
    check_seed(seed)


def falsify_plan(
    loaded: LoadedPlan,
    *,
    budget: int = 512,
    restarts: int = 16,
    iterations: int = 100,
    seed: int = 0,
) -> FalsifyReport:
    """Search for the chi that minimises the plan's exact robustness (and, for each hard
    constraint, its margin). SpecError for a budget below 1 or a negative seed."""
    check_falsify_options(budget, restarts, iterations, seed)
    from ..problem import make_problem

    problem = make_problem(loaded.mission, plan_smoothing(loaded))
    settings = FalsifySettings(budget=budget, restarts=restarts, iterations=iterations)
    theta: Theta = theta_arrays(loaded.theta)
    result = Falsifier(problem, settings)(theta, np.random.default_rng(seed))
    from ..mission.nan import check_robustness

    check_robustness(loaded.mission, theta, result.chi, result.rho, "the worst-case robustness")
    how = (f"the falsifier's worst chi ({result.evaluated} chi evaluated: box corners, a Latin "
           f"hypercube and {restarts} local searches, seed {seed}); formulas at that chi")
    outcomes = worst_outcomes(loaded, theta, problem.chi.names, result.chi[None],
                              np.asarray([result.rho]), np.asarray(result.formulas)[None],
                              how=how)
    return FalsifyReport(
        mission=loaded.mission.name,
        names=tuple(problem.chi.names),
        formula_names=tuple(loaded.mission.formulas),
        result=result,
        worst=tuple(outcomes),
        constraints=constraints_document(loaded.mission, result),
        settings=settings,
        seed=seed,
    )


def falsify_document(report: FalsifyReport, plan: str) -> dict[str, Any]:
    """Plain JSON data: the worst chi, its robustness, formulas and constraint margins."""
    r = report.result
    formulas = dict(zip(report.formula_names, r.formulas.tolist()))
    s = report.settings
    return {
        "plan": plan,
        "mission": report.mission,
        "worst_chi": dict(zip(report.names, r.chi.tolist())),
        "rho_exact": r.rho,
        "rho_smooth": r.rho_smooth,
        "satisfied": r.robust,  # the spec and every hard constraint
        "spec_satisfied": r.rho > 0,
        "formulas": formulas,
        "constraints": report.constraints,
        "constraints_satisfied": r.constraints_hold,
        "evaluated": r.evaluated,
        "seconds": r.seconds,
        "settings": {"budget": s.budget, "restarts": s.restarts, "iterations": s.iterations,
                     "seed": report.seed},
        "verdicts": {"rho_exact": verdict(r.rho), "rho_smooth": verdict(r.rho_smooth),
                     "formulas": verdicts(formulas)},
        "worst": outcomes_document(report.worst),
    }
