"""Global search for the planner's starting design, so a local optimiser escapes bad optima.

The cg planner optimises theta locally; on specs with disjunctions or sequencing (reach one
of several targets, keys before doors) it settles in whichever combination of disjuncts is
nearest the initial design. Before the first round this module can

1. optimise a batch of starting designs at once (the mission's initial design, uniform draws
   in the design box, draws held constant over the knots, draws near the initial design) as
   one vmapped, jitted projected-Adam program with a fixed batch size;
2. under a smoothing continuation: the smooth robustness' k rises in stages (by default
   k / 100, k / 10, k), k a runtime argument of the compiled loss, so the early stages see a
   smooth landscape over all disjuncts and the last one the mission's own;
3. for linear models whose spec the MILP can encode, add the nominal mixed-integer optimum
   (HiGHS, short time limit) as one more start, polished by the planner's own optimiser;

and scores every candidate by its EXACT robustness, worst over the examples; the best one
starts the planner. In the default mode ``auto`` the search only runs if the local optimiser fails
the nominal problem: the planner's own compiled optimiser first runs from the initial design
on the nominal chi alone (one extra optimisation), and only if that local optimum violates
the spec there (a structural failure, the wrong disjuncts, not a lack of robustness that
the counterexample rounds would fix) does the batch run. Where the local method works, the
planner then starts from the initial design as before, and nothing more is compiled.

The search is split along its seams: settings in ``_search_settings``, the report types in
``_search_report``, the batch program and its starts in ``_multistart``, the mixed-integer
seed in ``_mip_seed``; this module holds ``search_start`` and re-exports the rest, so every
name is still importable from here.
"""

from __future__ import annotations

import math
import time

import jax
import numpy as np

from ..jaxsetup import put, report_options
from ..lowerings import KeptOnce, mission_identity
from ..mip import PendingBound, milp_applies
from ..mission.spaces import Theta
from ..problem import Problem, ThetaResult, UpperBound, kept, summary
from ._mip_seed import mip_seed
from ._multistart import MultiStart as MultiStart
from ._multistart import draw_starts as draw_starts
from ._multistart import loss_at as loss_at
from ._multistart import worst_example_fn as worst_example_fn
from ._report import MipSeedReport as MipSeedReport
from ._report import SearchReport as SearchReport
from ._report import Start as Start
from ._report import StartScore as StartScore
from ._report import finite_or_minus_inf
from ._settings import CONTINUATION as CONTINUATION
from ._settings import DRAWN_KINDS as DRAWN_KINDS
from ._settings import MIP_SEED_MODES as MIP_SEED_MODES
from ._settings import NEAR as NEAR
from ._settings import SEARCH_MODES as SEARCH_MODES
from ._settings import ExamplesFn as ExamplesFn
from ._settings import LossAtFn as LossAtFn
from ._settings import OptimizerFn as OptimizerFn
from ._settings import SearchSettings as SearchSettings
from ._settings import validate as validate


def search_start(
    problem: Problem,
    settings: SearchSettings,
    theta0: Theta,
    examples: jax.Array,
    mask: jax.Array,
    optimizer: OptimizerFn,
    seed: int,
) -> Start:
    """The design the planner should start from, and the search's report.

    ``optimizer`` is the planner's compiled (theta0, examples, mask) -> ThetaResult; the
    initial design's local optimum under it for the nominal chi is the gate (mode auto) and
    the first candidate ("local"). Candidates are scored on ``examples``.
    """
    validate(settings)
    start = time.perf_counter()
    count = int(np.asarray(mask).sum())
    schedule = list(settings.schedule())

    gate = [math.nan]

    def report(ran: bool, reason: str, scores: list[StartScore], winner: int,
               mip: MipSeedReport | None = None, bound: UpperBound | None = None
               ) -> SearchReport:
        return SearchReport(settings.mode, ran, reason, count, schedule, int(settings.iterations),
                            scores, winner, mip, time.perf_counter() - start, gate[0], bound)

    if settings.mode == "off":
        return Start(theta0, None, report(False, "off: the planner starts from the initial "
                                          "design", [StartScore(0, "local", math.nan)], 0))
    # The gate: the initial design's local optimum for the nominal chi alone (the same
    # compiled optimiser, the nominal chi in slot 0 and a one-hot mask).
    # (in NumPy: eager JAX operations here compiled one-operation programs on a cold
    # plan's critical path)
    rows = np.array(examples)
    nominal = np.asarray(problem.chi.nominal, rows.dtype)
    same = count == 1 and bool(np.asarray(mask)[0]) and bool(np.all(rows[0] == nominal))
    rows[0] = nominal
    gate_examples = put(rows)
    gate_mask = put(np.arange(rows.shape[0]) == 0)
    # a few calls per plan: compile time is what counts; kept for the process
    score = kept(problem, ("gate-score",), lambda: KeptOnce(
        worst_example_fn(problem),
        mission_identity(problem.mission, "gate-score", problem.smoothing,
                         problem.constraint_weight), report_options()))
    local = optimizer(theta0, gate_examples, gate_mask)
    local_nominal = finite_or_minus_inf(score(local.theta, gate_examples, gate_mask))
    gate[0] = local_nominal
    if settings.mode == "auto" and local_nominal > 0:
        reason = (f"not needed: the initial design's local optimum for the nominal chi "
                  f"satisfies it (exact robustness {local_nominal:.6g})")
        rho = local_nominal if same else math.nan
        if same:  # the gate was round 1's optimisation
            return Start(local.theta, local, report(False, reason, [StartScore(0, "local", rho)],
                                                    0))
        return Start(theta0, None, report(False, reason, [StartScore(0, "init", rho)], 0))
    local_rho = finite_or_minus_inf(score(local.theta, examples, mask))
    scores = [StartScore(0, "local", local_rho)]
    thetas: list[Theta] = [local.theta]
    results: list[ThetaResult | None] = [local if same else None]

    # The mixed-integer seed first, where it applies: it is global over the disjuncts and
    # cheap on the small linear problems where the local optimum fails; the multi-start
    # batch then runs only if the seed did not already satisfy every example.
    # Beside it, on the spare core, the MILP that bounds what any design reaches: where the
    # local optimum fails, the spec may have no plan at all, and this proves it.
    mip_report = None
    bound: UpperBound | None = None
    if settings.mip_seed == "on" or (settings.mip_seed == "auto" and local_rho <= 0):
        pending = (PendingBound(problem.mission, time_limit=settings.bound_time_limit,
                                facets=settings.mip_facets, seed=seed)
                   if settings.mip_seed == "auto" and milp_applies(problem.mission) is None
                   else None)
        mip_report, candidate = mip_seed(problem, settings, theta0, examples, mask,
                                          optimizer, score, seed)
        if candidate is not None:
            theta_mip, result_mip, rho_mip = candidate
            scores.append(StartScore(len(scores), "mip", rho_mip))
            thetas.append(theta_mip)
            results.append(result_mip)
        if pending is not None:
            if max(sc.rho for sc in scores) > 0:  # a plan satisfies the examples
                pending.cancel()
            bound = pending.result()
        if bound is not None and bound.proves_infeasible:
            best = int(np.argmax([sc.rho for sc in scores]))
            return Start(thetas[best], results[best], report(
                False, f"no plan exists: {bound.blocking or summary(bound)}", scores, best,
                mip_report, bound))

    # Without continuation the initial design's batch run would repeat "local" exactly, so
    # the batch holds only the drawn starts.
    size = int(settings.starts) - (0 if settings.continuation else 1)
    solved = max(sc.rho for sc in scores) > 0
    ran = size > 0 and (settings.mode == "always" or not solved)
    if ran:
        rng = np.random.default_rng([int(seed), 0x5EA4C])
        drawn, kinds = draw_starts(problem.design, theta0, size, rng,
                                   include_init=settings.continuation)
        dtype = examples.dtype
        batch = {k: put(v, dtype) for k, v in drawn.items()}
        multi = kept(problem, ("multistart", settings.objective, settings.temperature,
                               int(settings.iterations), settings.learning_rate),
                     lambda: MultiStart(problem, settings))
        final, batch_rho = multi(batch, examples, mask, put(schedule, dtype))
        for i, kind in enumerate(kinds):
            scores.append(StartScore(len(scores), kind, finite_or_minus_inf(batch_rho[i])))
            thetas.append({k: v[i] for k, v in final.items()})
            results.append(None)

    rhos = np.asarray([s.rho for s in scores])
    winner = int(np.argmax(rhos))  # the first of equals: the local optimum wins ties
    reason = (f"the initial design's local optimum for the nominal chi violates it (exact "
              f"robustness {local_nominal:.6g})")
    if settings.mode == "always":
        reason = f"always (that local optimum's nominal robustness: {local_nominal:.6g})"
    elif winner == 0:
        # No start beat the local optimum, which was fitted to the nominal chi alone: the
        # search leaves the run as it found it, from the initial design on every example
        # (from that optimum, a 16-agent fleet's rounds stalled at -0.048, while from the
        # initial design they were robust in 3 rounds).
        return Start(theta0, None, report(ran, f"{reason}; no start beat that local optimum, "
                                          "so the planner starts from the initial design",
                                          scores, winner, mip_report, bound))
    return Start(thetas[winner], results[winner],
                 report(ran, reason, scores, winner, mip_report, bound))

