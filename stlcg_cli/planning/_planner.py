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

The planner is split along its seams: settings in ``_plan_settings`` (``settings_for``), the
result types in ``_plan_result``, the cost and constraint report in ``_plan_report`` and the
mip path in ``_plan_mip``; this module holds the loop and re-exports the rest, so every name
is still importable from here.
"""

from __future__ import annotations

import math
import os
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

import jax
import jax.numpy as jnp
import numpy as np

from ..jaxsetup import loop_options, put
from ..lowerings import compile_kept, mission_identity
from ..mip import milp_bound
from ..mission.model import Mission
from ..mission.simulate import initial_theta
from ..mission.spaces import Theta
from ..problem import (
    Falsifier,
    FalsifyResult,
    FalsifySettings,
    Problem,
    SteppedOptimizerFn,
    ThetaResult,
    UpperBound,
    interval_bound,
    kept,
    make_problem,
    make_theta_optimizer,
    sample_uniform,
    summary,
    tighter,
)
from ..search import Start, search_start
from ..verdicts import PlanStatus
from ._constraints import check_initial_feasibility
from ._infeasible import infeasible_result, judge_nominal
from ._mip_method import plan_mip
from ._report import constraint_notes as constraint_notes
from ._report import cost_terms as cost_terms
from ._result import PlanResult as PlanResult
from ._result import ProgressFn as ProgressFn
from ._result import Round as Round
from ._settings import METHODS as METHODS
from ._settings import PlannerSettings as PlannerSettings
from ._settings import settings_dict as settings_dict
from ._settings import settings_for as settings_for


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
    plan is judged by the same falsifier. ``progress`` is called after each round.

    ``mip_examples`` (rows of chi, default the nominal one) and ``mip_gain`` (default the
    mission's initial K) are for method mip only.
    """
    if settings.method == "mip":
        return with_bound(plan_mip(mission, settings, seed, progress, mip_examples, mip_gain),
                          interval_bound(mission))
    start = time.perf_counter()
    check_initial_feasibility(mission)
    rng = np.random.default_rng(seed)
    problem = problem_for(mission, settings)
    space = problem.chi
    dtype = jnp.float64 if jax.config.read("jax_enable_x64") else jnp.float32
    theta = initial_theta(mission, dtype)
    # What no design changes first (a start inside an obstacle): a bound below zero proves
    # that no plan exists, before any optimisation.
    bound = interval_bound(mission)
    if bound.proves_infeasible:
        return infeasible_result(mission, settings, seed, problem, theta,
                                 judge_nominal(problem, theta), bound, started=start)
    # Without exogenous parameters there is one chi (of size 0): plan it as the nominal
    # method does, whatever the method asked for.
    single = settings.method != "cg" or space.size == 0

    if space.size == 0:
        first = space.nominal[None]
        capacity, rounds = 1, 1
    elif settings.method == "cg":
        first = sample_uniform(space, rng, settings.initial_examples)
        capacity = settings.initial_examples + settings.max_rounds * settings.counterexamples
        rounds = settings.max_rounds
    elif settings.method == "dr":
        first = sample_uniform(space, rng, settings.dr_examples)
        capacity, rounds = settings.dr_examples, 1
    else:
        first = space.nominal[None]
        capacity, rounds = 1, 1
    buffer = np.zeros((capacity, space.size))
    buffer[: len(first)] = first
    count = len(first)
    counterexample = np.zeros(capacity, bool)

    compile_start = time.perf_counter()
    mask0 = put(np.arange(capacity) < count)
    examples0 = put(buffer, dtype)

    full_step = put(1.0, dtype)

    def build_optimizer() -> SteppedOptimizerFn:
        jitted = make_theta_optimizer(problem, iterations=settings.inner_iterations,
                                      learning_rate=settings.learning_rate,
                                      objective=settings.objective,
                                      temperature=settings.temperature)
        identity = mission_identity(mission, "optimizer", settings.smoothing,
                                    settings.constraint_weight, key)
        compiled: SteppedOptimizerFn = compile_kept(jitted, (theta, examples0, mask0, full_step),
                                                    identity, loop_options())
        return compiled

    # Compiled once per process for a mission and these settings (see ``programs``).
    key = ("optimizer", settings.inner_iterations, settings.learning_rate, settings.objective,
           settings.temperature, capacity, str(dtype))
    with ThreadPoolExecutor(2) as pool:
        # The falsifier compiles on the spare core while the optimiser compiles here (XLA
        # releases the GIL; cold, these are the two longest compiles of a plan), and goes on
        # compiling while the search and round 1 run: the first falsifier call comes after
        # round 1's optimisation.
        building = (pool.submit(falsifier_for, problem, settings.falsify_settings(), theta)
                    if spare_core() else None)
        stepped = kept(problem, key, build_optimizer)

        def optimizer(start: Theta, examples: jax.Array, mask: jax.Array) -> ThetaResult:
            return stepped(start, examples, mask, full_step)

        compile_seconds = time.perf_counter() - compile_start
        # The global search picks the starting design (by default only if the initial
        # design's local optimum, which round 1 would compute anyway, violates one of the
        # first examples).
        search_begin = time.perf_counter()
        initial = theta
        # Round 1 from the initial design, on the spare core while the search's gate runs:
        # used if the search keeps the initial design (it computes the same thing). The gate
        # holds the other core, so no retry runs ahead (the first round's start is the
        # initial design, which its full step improves on: on mission 1, 11.8 -> 1.5).
        ahead = (pool.submit(optimise_round, stepped, theta, examples0, mask0,
                             speculate=False) if spare_core() else None)
        begin = search_start(problem, settings.search_settings(), theta, examples0, mask0,
                             optimizer, seed)
        theta, first_result = begin.theta, begin.result
        if first_result is None and theta is initial and ahead is not None:
            first_result = ahead.result()
        search_seconds = time.perf_counter() - search_begin
        waiting = time.perf_counter()
        falsifier = (building.result() if building is not None
                     else falsifier_for(problem, settings.falsify_settings(), theta))
        compile_seconds += time.perf_counter() - waiting
    bound = tighter(bound, begin.report.bound)
    if bound.proves_infeasible:  # proven while the search's MIP seed ran
        return infeasible_result(mission, settings, seed, problem, theta,
                                 falsifier(theta, rng), bound, started=start,
                                 search=begin.report, compile_seconds=compile_seconds,
                                 optimise_seconds=search_seconds)

    # cg's second chance: the round after which a search skipped by its gate runs after all
    second_chance = max(2, rounds // 2) if not single and rounds >= 3 else rounds + 1
    stuck: tuple[float, float] | None = None  # the previous round's (score, objective)
    history: list[Round] = []
    previous: np.ndarray | None = None
    notes: list[str] = []
    optimise_start = time.perf_counter()
    worst: FalsifyResult | None = None
    for r in range(1, rounds + 1):
        round_start = time.perf_counter()
        mask = put(np.arange(capacity) < count)
        examples = put(buffer, dtype)
        if r == 1 and first_result is not None:  # the search (or ``ahead``) optimised round 1
            result = first_result
        else:
            result = optimise_round(stepped, theta, examples, mask)
        if single:
            # One round, optimised to convergence: warm-started passes until the loss stops
            # improving, at most max_rounds of them (the most any cg run spends).
            for _ in range(settings.max_rounds - 1):
                again = optimise_round(stepped, result.theta, examples, mask)
                gain = float(result.loss) - float(again.loss)
                result = again if gain > 0 else result
                if gain < 1e-3 * max(1.0, abs(float(result.loss))):
                    break
        theta = result.theta
        objective = float(result.loss)
        if not math.isfinite(objective):
            notes.append(f"round {r}: the objective is not finite")
        extra = None if previous is None else previous[None]
        worst = falsifier(theta, rng, extra)
        entry = Round(r, objective, worst.chi, worst.rho, worst.rho_smooth, count,
                      time.perf_counter() - round_start + (search_seconds if r == 1 else 0.0),
                      worst.worst_margin)
        history.append(entry)
        if progress is not None:
            progress(entry)
        if worst.robust or single:
            break
        learned = worst.violating_chis(settings.counterexamples, settings.tolerance)
        if not learned:  # unreachable: a plan that is not robust has a chi to learn from
            break
        learn = learned[0]
        if previous is not None and np.linalg.norm(learn - previous) <= settings.tolerance:
            notes.append(f"round {r}: the worst case repeated (within {settings.tolerance}) "
                         "while still violating the spec or a constraint; continuing")
        previous = learn
        for chi in learned:
            if count < capacity:
                buffer[count] = chi
                counterexample[count] = True
                count += 1
        score = min(worst.rho, worst.worst_margin)
        stalled = has_stalled(stuck, (score, objective))
        stuck = (score, objective)
        if (second_chance <= r < rounds and stalled and settings.search == "auto"
                and len(begin.report.scores) == 1):
            # Half the rounds gone, still not robust and no longer improving, with the search
            # skipped because the nominal local optimum held: that optimum's margin is too
            # thin for the box. Search now, on every example so far (counterexamples
            # included), and go on from the best start. A loop that is still improving (the
            # paper's missions converge over up to 10 rounds) is left alone.
            retry = search_start(
                problem, replace(settings, search="always").search_settings(), theta,
                put(buffer, dtype), put(np.arange(capacity) < count),
                optimizer, seed)
            begin = Start(begin.theta, begin.result, replace(
                retry.report, reason=f"after round {r} (not robust yet): {retry.report.reason}"))
            # The winner scores best on the examples; it replaces the current design only
            # if the adversary agrees (on the paper's missions the search's winner, a fresh
            # start, held the examples at 0.07 but failed the box by more than the design
            # it would replace: 3 of 4 second chances turned a near miss into a failure).
            verdict = "kept the current design"
            if retry.report.best.rho > -math.inf:
                rival = falsifier(retry.theta, rng, learn[None])
                rival_score = min(rival.rho, rival.worst_margin)
                if rival_score > score:
                    theta = retry.theta
                    verdict = f"adopted: worst case {rival_score:.4g} against {score:.4g}"
                else:
                    verdict = (f"kept the current design: the winner's worst case "
                               f"{rival_score:.4g} is no better than {score:.4g}")
            notes.append(f"round {r}: not robust yet; the global search ran "
                         f"({begin.report.best.kind} start won; {verdict})")
    if worst is None:  # unreachable: rounds >= 1, and every round runs the falsifier
        raise RuntimeError("the planner ran no round")
    # The first search ran before the loop; a second chance ran inside it.
    optimise_seconds = time.perf_counter() - optimise_start + search_seconds
    theta_finite = all(bool(np.all(np.isfinite(np.asarray(v)))) for v in theta.values())
    if not theta_finite or math.isnan(worst.rho) or np.isnan(worst.constraint_margins).any():
        status = PlanStatus.FAILED
        notes.append("the plan has non-finite values")
    else:
        status = PlanStatus.ROBUST if worst.robust else PlanStatus.NOT_ROBUST
    notes.extend(constraint_notes(worst, mission.dt))
    if status == PlanStatus.NOT_ROBUST:
        # say whether a plan can exist at all: the MILP's bound, if the search did not run it
        if begin.report.bound is None:
            bound = tighter(bound, milp_bound(mission, time_limit=settings.bound_time_limit,
                                              facets=settings.mip_facets, seed=seed))
        if bound.proves_infeasible:
            status = PlanStatus.INFEASIBLE
            notes.append(f"no plan exists: {bound.blocking or summary(bound)}")
        else:
            notes.append(summary(bound))
    return PlanResult(
        mission=mission,
        settings=settings,
        seed=seed,
        theta={k: np.asarray(v) for k, v in theta.items()},
        examples=buffer[:count].copy(),
        counterexample=counterexample[:count].copy(),
        history=history,
        worst=worst,
        worst_formulas=worst.formulas,
        effort_nominal=worst.effort_nominal,
        rho_nominal=worst.rho_nominal,
        compile_seconds=compile_seconds,
        optimise_seconds=optimise_seconds,
        total_seconds=time.perf_counter() - start,
        status=status,
        notes=notes,
        cost=cost_terms(problem, theta),
        search=begin.report,
        bound=bound,
    )


def with_bound(result: PlanResult, bound: UpperBound) -> PlanResult:
    """``result`` with ``bound`` recorded; a plan that is not robust becomes infeasible if
    the bound proves that no plan exists."""
    if bound.proves_infeasible and result.status == PlanStatus.NOT_ROBUST:
        return replace(result, status=PlanStatus.INFEASIBLE, bound=bound, notes=[
            *result.notes, f"no plan exists: {bound.blocking or summary(bound)}"])
    return replace(result, bound=bound)


#: The step scales a round retries at, in turn, while its optimisation has not improved on
#: its start by more than ``RETRY_GAIN`` of the start's loss (1 is the learning rate as given).
RETRY_STEPS = (0.2, 0.04)
RETRY_GAIN = 1e-3


def optimise_round(stepped: SteppedOptimizerFn, theta: Theta, examples: jax.Array,
                   mask: jax.Array, *, speculate: bool = True) -> ThetaResult:
    """A round's optimisation from ``theta``: the compiled optimiser at the full step, and, if
    that did not lower the example loss, again at the smaller steps of ``RETRY_STEPS`` (the
    lowest loss kept). ``speculate``: run the first retry on the spare core beside the full
    step (False where that core is taken).

    A warm start is why: a fresh Adam's first steps are about the learning rate in every
    coordinate, which throws a converged design out of its basin; on mission 1 the late
    rounds then ended where they began (the best iterate was the start itself), and 3 of 50
    seeds ran out of rounds a few hundredths short of robust. A fifth of the step improved
    all three (the paper's L-BFGS-B has a line search for the same reason).
    """
    def at(scale: float) -> ThetaResult:
        return stepped(theta, examples, mask, put(scale, examples.dtype))

    with ThreadPoolExecutor(1) as pool:
        # the first retry runs on the spare core beside the full step (it is used only if
        # the full step did not improve; the choice is the same as running them in turn)
        first_retry = pool.submit(at, RETRY_STEPS[0]) if speculate and spare_core() else None
        result = at(1.0)
        start_loss = float(np.asarray(result.losses)[0])  # the first iterate is theta itself
        for i, scale in enumerate(RETRY_STEPS):
            if not start_loss - float(result.loss) <= RETRY_GAIN * abs(start_loss):
                break
            again = first_retry.result() if i == 0 and first_retry is not None else at(scale)
            if float(again.loss) < float(result.loss):
                result = again
    return result


def spare_core() -> bool:
    """Whether this process may use a second CPU core for work it might not need."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        cores = os.cpu_count() or 1
    return cores >= 2


def problem_for(mission: Mission, settings: PlannerSettings) -> Problem:
    """The mission's problem at the settings' smoothing and constraint weight (kept for the
    process, with the programs compiled from it)."""
    return kept(mission, ("problem", settings.smoothing, settings.constraint_weight),
                lambda: make_problem(mission, settings.smoothing,
                                     constraint_weight=settings.constraint_weight))


def falsifier_for(problem: Problem, settings: FalsifySettings, theta: Theta) -> Falsifier:
    """The compiled adversary for ``problem`` and ``settings`` (kept for the process: the
    planner's rounds and a judge with the same settings share it)."""
    dtype = str(next(iter(theta.values())).dtype)

    def build() -> Falsifier:
        falsifier = Falsifier(problem, settings)
        falsifier.warm_up(theta, mission_identity(
            problem.mission, "falsifier", problem.smoothing, problem.constraint_weight,
            settings, dtype))
        return falsifier

    return kept(problem, ("falsifier", settings, dtype), build)


def has_stalled(before: tuple[float, float] | None, now: tuple[float, float]) -> bool:
    """Whether a cg round made no progress: its worst-case score min(rho, worst margin) rose
    by at most 1e-3 AND its objective over the examples fell by at most 1 %.

    Both, because the worst case alone can sit still while the plan improves: mission 2's
    sits at -2.0 for five rounds while its objective falls from 1.7 to 0.28, and it converges
    at round 6 without a search (with one, at round 5, it took 66 s instead of 20 s).
    """
    if before is None:
        return False
    (score0, objective0), (score, objective) = before, now
    return score - score0 <= 1e-3 and objective0 - objective <= 0.01 * abs(objective0)

