"""The plan record of a mission that has no plan: the bound that proves it, the design at hand
judged at the nominal chi, and the note that names what blocks."""

from __future__ import annotations

import time

import jax
import jax.numpy as jnp
import numpy as np

from ..jaxsetup import put
from ..mission.model import Mission
from ..mission.spaces import Theta
from ..problem import FalsifyResult, Problem, UpperBound, summary
from ..search import SearchReport
from ..verdicts import PlanStatus
from ._report import cost_terms
from ._result import PlanResult, Round
from ._settings import PlannerSettings


def judge_nominal(problem: Problem, theta: Theta) -> FalsifyResult:
    """The exact robustness, formulas and constraint margins of ``theta`` at the nominal chi
    (no adversary: nothing else is needed to record a plan that cannot exist)."""
    start = time.perf_counter()
    dtype = next(iter(theta.values())).dtype
    chi = put(problem.chi.nominal, dtype)

    def values(th: Theta, c: jax.Array) -> tuple[jax.Array, ...]:
        traces = problem.constraint_traces(th, c)
        steps = (jnp.argmin(traces, axis=1) if traces.shape[0]
                 else jnp.zeros(0, jnp.int32))
        return (problem.rho_exact(th, c), problem.rho_smooth(th, c),
                problem.formulas_exact(th, c), problem.effort(th, c),
                problem.constraints_exact(th, c), steps)

    rho, smooth, formulas, effort, margins, steps = jax.jit(values)(theta, chi)
    nominal = np.asarray(problem.chi.nominal, float)
    names = problem.constraint_names
    return FalsifyResult(
        chi=nominal, rho=float(rho), rho_smooth=float(smooth), formulas=np.asarray(formulas),
        rho_nominal=float(rho), effort_nominal=float(effort), evaluated=1,
        seconds=time.perf_counter() - start, constraint_names=names,
        constraint_margins=np.asarray(margins, float),
        constraint_chis=np.tile(nominal, (len(names), 1)),
        constraint_steps=np.asarray(steps, int), constraints_nominal=np.asarray(margins, float))


def infeasible_result(
    mission: Mission,
    settings: PlannerSettings,
    seed: int,
    problem: Problem,
    theta: Theta,
    worst: FalsifyResult,
    bound: UpperBound,
    *,
    started: float,
    examples: np.ndarray | None = None,
    counterexample: np.ndarray | None = None,
    history: list[Round] | None = None,
    search: SearchReport | None = None,
    compile_seconds: float = 0.0,
    optimise_seconds: float = 0.0,
) -> PlanResult:
    """A ``PlanResult`` with status infeasible: ``bound`` proves that no design satisfies the
    spec at every chi of the box; ``theta`` is the design at hand, judged by ``worst``."""
    size = problem.chi.size
    return PlanResult(
        mission=mission,
        settings=settings,
        seed=seed,
        theta={k: np.asarray(v) for k, v in theta.items()},
        examples=np.zeros((0, size)) if examples is None else examples,
        counterexample=np.zeros(0, bool) if counterexample is None else counterexample,
        history=history or [],
        worst=worst,
        worst_formulas=worst.formulas,
        effort_nominal=worst.effort_nominal,
        rho_nominal=worst.rho_nominal,
        compile_seconds=compile_seconds,
        optimise_seconds=optimise_seconds,
        total_seconds=time.perf_counter() - started,
        status=PlanStatus.INFEASIBLE,
        notes=[f"no plan exists: {bound.blocking or summary(bound)}"],
        cost=cost_terms(problem, theta),
        search=search,
        bound=bound,
    )
