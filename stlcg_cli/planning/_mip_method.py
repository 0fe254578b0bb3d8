"""Method mip: one mixed-integer solve (``mip``), then the falsifier's verdict on its plan."""

from __future__ import annotations

import math
import time

import jax
import jax.numpy as jnp
import numpy as np

from ..mission.model import Mission
from ..problem import Falsifier, make_problem
from ..verdicts import PlanStatus
from ._report import cost_terms
from ._result import PlanResult, ProgressFn, Round
from ._settings import PlannerSettings


def plan_mip(
    mission: Mission,
    settings: PlannerSettings,
    seed: int,
    progress: ProgressFn | None,
    examples: np.ndarray | None,
    gain: np.ndarray | None,
) -> PlanResult:
    """One mixed-integer solve, then the falsifier's verdict on its plan."""
    from ..mip import QUADRATIC_TANGENTS, check_encodable, solve_mip

    start = time.perf_counter()
    check_encodable(mission)
    problem = make_problem(mission, settings.smoothing)
    space = problem.chi
    chis = space.nominal[None] if examples is None else np.atleast_2d(examples)
    solved = solve_mip(mission, chis, gain=gain, time_limit=settings.mip_time_limit,
                       facets=settings.mip_facets, seed=seed)
    report = solved.report
    dtype = jnp.float64 if jax.config.read("jax_enable_x64") else jnp.float32
    theta = {k: jnp.asarray(v, dtype) for k, v in solved.theta.items()}
    falsifier = Falsifier(problem, settings.falsify_settings())
    judge_start = time.perf_counter()
    worst = falsifier(theta, np.random.default_rng(seed))
    objective = -report.objective if report.has_solution else math.nan
    entry = Round(1, objective, worst.chi, worst.rho, worst.rho_smooth, len(chis),
                  time.perf_counter() - judge_start + report.solver_seconds)
    if progress is not None:
        progress(entry)
    notes = [f"mip: {report.status}, gap {report.gap:.3g}, {report.solver_seconds:.1f} s in "
             f"{report.solver}; {report.continuous} continuous and {report.binary} binary "
             f"variables, {report.constraints} constraints; claimed robustness "
             f"{report.claimed_rho:.6g}, re-simulated {min(report.resimulated_rho):.6g}"]
    if mission.cost.quadratic:
        notes.append(f"mip: the quadratic cost enters the objective by tangents, "
                     f"{QUADRATIC_TANGENTS} per weighted square over its variable's range "
                     f"(under-estimated by at most {report.quadratic_error:.3g}); the cost "
                     "reported is the exact one")
    if not report.has_solution:
        notes.append("mip: the solver found no solution; the plan file holds the initial "
                     "design")
        status = PlanStatus.FAILED
    else:
        status = PlanStatus.ROBUST if worst.rho > 0 else PlanStatus.NOT_ROBUST
    return PlanResult(
        mission=mission,
        settings=settings,
        seed=seed,
        theta={k: np.asarray(v) for k, v in theta.items()},
        examples=np.asarray(chis, float),
        counterexample=np.zeros(len(chis), bool),
        history=[entry],
        worst=worst,
        worst_formulas=worst.formulas,
        effort_nominal=worst.effort_nominal,
        rho_nominal=worst.rho_nominal,
        compile_seconds=report.build_seconds,
        optimise_seconds=report.solver_seconds,
        total_seconds=time.perf_counter() - start,
        status=status,
        notes=notes,
        mip=report,
        cost=cost_terms(problem, theta),
    )

