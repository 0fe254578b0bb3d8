"""The mixed-integer seed: the nominal MILP's plan (HiGHS, short time limit), polished by the
planner's optimiser, as one more candidate start for linear models."""

from __future__ import annotations

import importlib.util
import math
import time

import jax
import jax.numpy as jnp
import numpy as np

from ..errors import SpecError
from ..mission.constraints import constraint_values_fn
from ..mission.simulate import rollout_fn, table_names
from ..mission.spaces import Theta
from ..problem import Problem, ThetaResult
from ._report import MipSeedReport, finite_or_minus_inf
from ._settings import ExamplesFn, OptimizerFn, SearchSettings


def mip_seed(
    problem: Problem,
    settings: SearchSettings,
    theta0: Theta,
    examples: jax.Array,
    mask: jax.Array,
    optimizer: OptimizerFn,
    score: ExamplesFn,
    seed: int,
) -> tuple[MipSeedReport, tuple[Theta, ThetaResult | None, float] | None]:
    """Solve the nominal MILP (if it can be) and polish its plan with the planner's optimiser;
    the report and (theta, its optimiser result or None, exact worst-example robustness)."""
    mission = problem.mission
    t0 = time.perf_counter()

    def skipped(note: str) -> tuple[MipSeedReport, None]:
        return MipSeedReport(False, "skipped", note, time.perf_counter() - t0, math.nan), None

    if mission.model.linear is None:
        return skipped(f"model '{mission.model.id}' is not linear")
    if importlib.util.find_spec("highspy") is None:
        return skipped("HiGHS is not installed (pip install 'stlplan[mip]')")
    from ..mip import check_encodable, solve_staged

    try:
        # a seed: quadratic costs are left to the optimiser that polishes it
        check_encodable(mission, ignore_quadratic=True)
        solved = solve_staged(mission, problem.chi.nominal, time_limit=settings.mip_time_limit,
                              facets=settings.mip_facets, seed=seed,
                              constraint_slack=_seed_slack(problem, theta0, settings))
    except SpecError as err:
        return skipped(f"the spec or design is not MIP-encodable: {err.message}")
    status = solved.stages[-1].status if solved.stages else "skipped"
    if solved.theta is None:
        return MipSeedReport(True, status, f"no solution within the time limit: "
                             f"{solved.summary()}", time.perf_counter() - t0, math.nan), None
    dtype = examples.dtype
    raw = {k: jnp.asarray(v, dtype) for k, v in solved.theta.items()}
    raw_rho = finite_or_minus_inf(score(raw, examples, mask))
    polished = optimizer(raw, examples, mask)
    polished_rho = finite_or_minus_inf(score(polished.theta, examples, mask))
    note = (f"{solved.summary()}; {solved.seconds:.1f} s in all (claimed "
            f"{solved.claimed:.6g}); polished by the optimiser: {polished_rho:.6g}")
    if mission.cost.quadratic:
        note += ("; the seed's MILP leaves the quadratic cost out (its objective is the "
                 "robustness), the optimiser that polishes it minimises it")
    out = MipSeedReport(True, status, note, time.perf_counter() - t0, raw_rho)
    if polished_rho >= raw_rho:
        return out, (polished.theta, polished, polished_rho)
    return out, (raw, None, raw_rho)


def _seed_slack(problem: Problem, theta0: Theta, settings: SearchSettings) -> np.ndarray:
    """(n_constraints, N): how far inside its bounds the nominal MILP keeps each hard
    constraint at each step. The sum of the soft margin's largest error (so the polishing
    optimiser's penalty does not push the seed away) and the most the exogenous box can move
    the margin, |d value / d chi| . half-width at the nominal chi, the derivative of the
    constrained expression (exact for the affine closed loops the MILP encodes: there it does
    not depend on the design). Not of the margin: a two-sided margin min(v - lo, hi - v) at
    a tie (an arena's centre) has derivative 0 there."""
    mission = problem.mission
    n = mission.steps + 1
    soft = math.log(2 * n) / settings.smoothing
    names = problem.constraint_names
    if not names:
        return np.zeros((0, n))
    nominal = jnp.asarray(problem.chi.nominal, next(iter(theta0.values())).dtype)
    half = 0.5 * (problem.chi.upper - problem.chi.lower)
    if problem.chi.size == 0:
        return np.full((len(names), n), soft)
    rollout = rollout_fn(mission)
    values = constraint_values_fn(mission, table_names(mission))
    jac = jax.jacfwd(lambda th, chi: values(rollout(th, chi).table), argnums=1)(
        theta0, nominal)  # (n_c, N, d)
    spread = np.asarray(jnp.where(jnp.isfinite(jac), jnp.abs(jac), 0.0)) @ half
    return soft + spread

