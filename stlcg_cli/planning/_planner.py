"""The planners: counterexample-guided Gauss-Seidel (cg), domain randomisation (dr), nominal.

cg (Algorithm 1 of the paper, with a strong adversary): start from N0 chi drawn uniformly in
the box; each round optimise theta over all examples so far, then run the falsifier on that
theta. Stop as soon as the worst case it finds has positive EXACT robustness (the plan holds
against everything the adversary tried), otherwise add that chi and go on, for at most M
rounds. A worst case that repeats within ``tolerance`` of the previous one while still
violating the spec does not stop the loop: the paper stops there, but that is how its weak
adversary declared failing plans converged.

dr and nominal have a single round, but optimise it to convergence: warm-started passes of
``inner_iterations`` until the loss improves by less than 0.1 %, at most ``max_rounds``
passes, so that no baseline gets less optimisation than cg may spend.

mip solves one mixed-integer program over the nominal chi (or given examples) with HiGHS
(see ``mip``); its plan is then judged by the same falsifier as every other method.

This module holds the algorithm; beside it: the run's context and examples (``_run``), the
use of a second core (``_ahead``: compiles side by side, round 1 beside the search's gate, a
round's retry beside its full step), cg's second chance (``_second_chance``), the mip method
(``_mip_method``), the record of a plan that cannot exist (``_infeasible``) and the result's
cost and notes (``_report``).
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import jax
import numpy as np

from ..mip import milp_bound
from ..mission.model import Mission
from ..mission.spaces import Theta
from ..problem import FalsifyResult, ThetaResult, UpperBound, interval_bound, summary, tighter
from ..verdicts import PlanStatus
from ._ahead import Started, optimise_round, start
from ._infeasible import infeasible_result, judge_nominal
from ._mip_method import plan_mip
from ._report import constraint_notes, cost_terms
from ._result import PlanResult, ProgressFn, Round
from ._run import Run, new_run
from ._second_chance import has_stalled, second_chance, wanted
from ._settings import PlannerSettings


def plan(
    mission: Mission,
    settings: PlannerSettings,
    seed: int = 0,
    progress: ProgressFn | None = None,
    *,
    mip_examples: np.ndarray | None = None,
    mip_gain: np.ndarray | None = None,
) -> PlanResult:
    """Plan for ``mission`` with ``settings.method`` (cg, dr, nominal or mip) and ``seed``.

    cg draws ``initial_examples`` chi, then each round optimises theta over all examples and
    asks the falsifier for the worst chi, until that worst case has positive exact robustness
    (status ``PlanStatus.ROBUST``) or ``max_rounds`` have run (``NOT_ROBUST``); the global
    search for a starting design runs first when ``settings.search`` asks for it. dr and
    nominal optimise one round to convergence; mip solves one mixed-integer program. Every
    plan is judged by the same falsifier. A proven upper bound below zero on the robustness
    any design reaches ends the run with ``INFEASIBLE``. ``progress`` is called after each
    round.

    ``mip_examples`` (rows of chi, default the nominal one) and ``mip_gain`` (default the
    mission's initial K) are for method mip only.
    """
    if settings.method == "mip":
        return with_bound(plan_mip(mission, settings, seed, progress, mip_examples, mip_gain),
                          interval_bound(mission))
    run = new_run(mission, settings, seed)
    # What no design changes first (a start inside an obstacle): a bound below zero proves
    # that no plan exists, before any optimisation.
    bound = interval_bound(mission)
    if bound.proves_infeasible:
        return infeasible_result(mission, settings, seed, run.problem, run.theta,
                                 judge_nominal(run.problem, run.theta), bound,
                                 started=run.started)
    started = start(run)
    bound = tighter(bound, started.begin.report.bound)
    if bound.proves_infeasible:  # proven while the search's MIP seed ran
        theta = started.begin.theta
        return infeasible_result(mission, settings, seed, run.problem, theta,
                                 started.falsifier(theta, run.rng), bound, started=run.started,
                                 search=started.begin.report,
                                 compile_seconds=started.compile_seconds,
                                 optimise_seconds=started.search_seconds)
    optimise_start = time.perf_counter()
    theta, history, worst = rounds(run, started, progress)
    # the first search ran before the loop; a second chance ran inside it
    seconds = time.perf_counter() - optimise_start + started.search_seconds
    return finish(run, started, theta, history, worst, bound, seconds)


def rounds(run: Run, started: Started, progress: ProgressFn | None
           ) -> tuple[Theta, list[Round], FalsifyResult]:
    """Algorithm 1 of the paper: optimise theta over the examples, ask the adversary for the
    worst chi, stop if it satisfies the spec, else learn it and go on (at most M rounds).
    The final design, one ``Round`` per round, and the adversary's last verdict."""
    settings = run.settings
    worst: FalsifyResult | None = None
    theta = started.begin.theta
    history: list[Round] = []
    previous: np.ndarray | None = None  # the last counterexample
    stuck: tuple[float, float] | None = None  # the previous round's (score, objective)
    for r in range(1, run.rounds + 1):
        round_start = time.perf_counter()
        examples, mask = run.examples.on_device(run.dtype)
        if r == 1 and started.first is not None:  # the search (or round 1 ahead) did it
            result = started.first
        else:
            result = optimise_round(started.stepped, theta, examples, mask)
        if run.single:
            result = converge(run, started, result, examples, mask)
        theta, objective = result.theta, float(result.loss)
        if not math.isfinite(objective):
            run.notes.append(f"round {r}: the objective is not finite")
        worst = started.falsifier(theta, run.rng, None if previous is None else previous[None])
        history.append(Round(r, objective, worst.chi, worst.rho, worst.rho_smooth,
                             run.examples.count,
                             time.perf_counter() - round_start
                             + (started.search_seconds if r == 1 else 0.0),
                             worst.worst_margin))
        if progress is not None:
            progress(history[-1])
        if worst.robust or run.single:
            break
        learned = worst.violating_chis(settings.counterexamples, settings.tolerance)
        if not learned:  # unreachable: a plan that is not robust has a chi to learn from
            break
        if previous is not None and np.linalg.norm(learned[0] - previous) <= settings.tolerance:
            run.notes.append(f"round {r}: the worst case repeated (within "
                             f"{settings.tolerance}) while still violating the spec or a "
                             "constraint; continuing")
        previous = learned[0]
        for chi in learned:
            run.examples.add(chi)
        score = min(worst.rho, worst.worst_margin)
        stalled = has_stalled(stuck, (score, objective))
        stuck = (score, objective)
        if wanted(run, started, r, stalled):
            theta = second_chance(run, started, theta, score, previous, r)
    if worst is None:  # unreachable: rounds >= 1, and every round runs the falsifier
        raise RuntimeError("the planner ran no round")
    return theta, history, worst


def converge(run: Run, started: Started, result: ThetaResult, examples: jax.Array,
             mask: jax.Array) -> ThetaResult:
    """A single round's optimisation taken to convergence: warm-started passes until the
    loss stops improving, at most max_rounds of them (the most any cg run spends)."""
    for _ in range(run.settings.max_rounds - 1):
        again = optimise_round(started.stepped, result.theta, examples, mask)
        gain = float(result.loss) - float(again.loss)
        result = again if gain > 0 else result
        if gain < 1e-3 * max(1.0, abs(float(result.loss))):
            break
    return result


def finish(run: Run, started: Started, theta: Theta, history: list[Round],
           worst: FalsifyResult, bound: UpperBound, optimise_seconds: float) -> PlanResult:
    """The run's result: its status (failed if anything is not finite; for a plan that is
    not robust, infeasible if the MILP's bound proves that none exists) and notes."""
    mission, settings, notes = run.mission, run.settings, run.notes
    theta_finite = all(bool(np.all(np.isfinite(np.asarray(v)))) for v in theta.values())
    if not theta_finite or math.isnan(worst.rho) or np.isnan(worst.constraint_margins).any():
        status = PlanStatus.FAILED
        notes.append("the plan has non-finite values")
    else:
        status = PlanStatus.ROBUST if worst.robust else PlanStatus.NOT_ROBUST
    notes.extend(constraint_notes(worst, mission.dt))
    if status == PlanStatus.NOT_ROBUST:
        # say whether a plan can exist at all: the MILP's bound, if the search did not run it
        if started.begin.report.bound is None:
            bound = tighter(bound, milp_bound(mission, time_limit=settings.bound_time_limit,
                                              facets=settings.mip_facets, seed=run.seed))
        if bound.proves_infeasible:
            status = PlanStatus.INFEASIBLE
            notes.append(f"no plan exists: {bound.blocking or summary(bound)}")
        else:
            notes.append(summary(bound))
    examples = run.examples
    return PlanResult(
        mission=mission,
        settings=settings,
        seed=run.seed,
        theta={k: np.asarray(v) for k, v in theta.items()},
        examples=examples.buffer[:examples.count].copy(),
        counterexample=examples.counterexample[:examples.count].copy(),
        history=history,
        worst=worst,
        worst_formulas=worst.formulas,
        effort_nominal=worst.effort_nominal,
        rho_nominal=worst.rho_nominal,
        compile_seconds=started.compile_seconds,
        optimise_seconds=optimise_seconds,
        total_seconds=time.perf_counter() - run.started,
        status=status,
        notes=notes,
        cost=cost_terms(run.problem, theta),
        search=started.begin.report,
        bound=bound,
    )


def with_bound(result: PlanResult, bound: UpperBound) -> PlanResult:
    """``result`` with ``bound`` recorded; a plan that is not robust becomes infeasible if
    the bound proves that no plan exists."""
    if bound.proves_infeasible and result.status == PlanStatus.NOT_ROBUST:
        return replace(result, status=PlanStatus.INFEASIBLE, bound=bound, notes=[
            *result.notes, f"no plan exists: {bound.blocking or summary(bound)}"])
    return replace(result, bound=bound)
