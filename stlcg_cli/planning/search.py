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
"""

from __future__ import annotations

import importlib.util
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from .._jax import jit_once
from ..errors import SpecError
from ..mission.constraints import constraint_values_fn
from ..mission.simulate import rollout_fn, table_names
from ..mission.spaces import DesignSpace, Theta
from .optimize import ThetaResult, projected_adam
from .problem import Problem
from .programs import kept

SEARCH_MODES = ("auto", "always", "off")
MIP_SEED_MODES = ("auto", "on", "off")
#: The continuation's stages, as factors of the mission's smoothing k (the last is k itself).
CONTINUATION = (0.01, 0.1, 1.0)
#: Kinds of drawn starts, in the order they cycle through the batch after the initial design.
DRAWN_KINDS = ("random", "constant", "near")
#: Half-width of a "near" start's box around the initial design, as a fraction of the box.
NEAR = 0.1

OptimizerFn = Callable[[Theta, jax.Array, jax.Array], ThetaResult]


@dataclass(frozen=True)
class SearchSettings:
    """How the starting design is searched for (see the module docstring)."""

    mode: str = "auto"  # auto: if the local optimum for the nominal chi violates it; always
    starts: int = 16  # designs optimised together in the batch (the initial one included)
    continuation: bool = True
    mip_seed: str = "auto"  # auto: if linear, encodable, HiGHS present, best batch rho <= 0
    mip_time_limit: float = 15.0
    mip_facets: int = 16
    smoothing: float = 1000.0  # the mission's k: the continuation's last stage
    iterations: int = 500  # optimiser steps per stage
    learning_rate: float = 0.05
    objective: str = "mean"
    temperature: float = 10.0

    def schedule(self) -> tuple[float, ...]:
        """The continuation's k, stage by stage."""
        if not self.continuation:
            return (float(self.smoothing),)
        return tuple(float(self.smoothing) * f for f in CONTINUATION)


@dataclass(frozen=True)
class StartScore:
    """One candidate start after optimisation: its exact robustness, worst over the examples."""

    index: int
    kind: str  # local | init | random | constant | near | mip
    rho: float


@dataclass(frozen=True)
class MipSeedReport:
    """What the mixed-integer seed did (or why it did not run)."""

    ran: bool
    status: str  # the solver's status, or "skipped"
    note: str
    seconds: float
    rho: float  # exact robustness of the MILP's own plan, worst over the examples


@dataclass(frozen=True)
class SearchReport:
    """The global search's record, for the plan file and the CLI."""

    mode: str
    ran: bool  # whether the multi-start batch ran
    reason: str
    examples: int
    smoothing: list[float]  # the continuation's k, stage by stage
    iterations: int  # per stage
    scores: list[StartScore]
    winner: int  # index into scores
    mip: MipSeedReport | None
    seconds: float
    #: the gate: exact robustness at the nominal chi of the initial design's local optimum for
    #: the nominal chi alone (nan when the search is off)
    gate_rho: float = math.nan

    @property
    def best(self) -> StartScore:
        return self.scores[self.winner]

    def as_dict(self) -> dict[str, Any]:
        from ..io import finite_or_none

        best = self.best
        return {
            "mode": self.mode,
            "ran": self.ran,
            "reason": self.reason,
            "examples": self.examples,
            "smoothing": self.smoothing,
            "iterations": self.iterations,
            "winner": {"index": best.index, "kind": best.kind,
                       "rho_exact": finite_or_none(best.rho)},
            "starts": [{"index": s.index, "kind": s.kind, "rho_exact": finite_or_none(s.rho)}
                       for s in self.scores],
            "mip": None if self.mip is None else {**asdict(self.mip),
                                                  "rho": finite_or_none(self.mip.rho)},
            "seconds": self.seconds,
            "gate_rho_nominal": finite_or_none(self.gate_rho),
        }

    def summary(self) -> str:
        """One line for the CLI."""
        best = self.best
        if not self.ran and self.mip is None:
            return f"search ({self.mode}): {self.reason}"
        return (f"search ({self.mode}): start {best.index} ({best.kind}) won with exact "
                f"robustness {best.rho:.6g} on {self.examples} examples, of {len(self.scores)} "
                f"starts (the initial design's local optimum: {self.scores[0].rho:.6g}); "
                f"{self.seconds:.1f} s")


@dataclass(frozen=True)
class Start:
    """The design the planner starts from; ``result`` is the planner optimiser's own result on
    the same examples when the winner came from it (so the first round need not repeat it)."""

    theta: Theta
    result: ThetaResult | None
    report: SearchReport


def validate(settings: SearchSettings) -> None:
    """SpecError for a setting out of range."""
    if settings.mode not in SEARCH_MODES:
        raise SpecError(f"search must be one of {', '.join(SEARCH_MODES)}, got "
                        f"'{settings.mode}'")
    if settings.mip_seed not in MIP_SEED_MODES:
        raise SpecError(f"mip_seed must be one of {', '.join(MIP_SEED_MODES)}, got "
                        f"'{settings.mip_seed}'")
    if int(settings.starts) < 1:
        raise SpecError(f"starts must be at least 1, got {settings.starts}")
    if not settings.mip_time_limit > 0:
        raise SpecError(f"mip_seed_time_limit must be positive, got {settings.mip_time_limit}")


def loss_at(problem: Problem, objective: str, temperature: float):
    """(theta, examples, mask, k) -> the planner's example loss (``optimize.example_loss``)
    with the spec's smooth robustness at k: the mean of J over the masked examples, or the
    soft worst case, plus mu times the hard constraints' violation summed over the examples."""
    if problem.cost_and_violation_at is None:
        raise ValueError("the problem has no cost_and_violation_at")
    terms = jax.vmap(problem.cost_and_violation_at, in_axes=(None, 0, None))
    mu = problem.constraint_weight
    constrained = problem.has_constraints

    def loss(theta: Theta, examples: jax.Array, mask: jax.Array, k: jax.Array) -> jax.Array:
        J, V = terms(theta, examples, k)
        count = jnp.maximum(mask.astype(J.dtype).sum(), 1.0)
        if objective == "mean":
            value = jnp.sum(jnp.where(mask, J, 0.0)) / count
        else:
            scaled = jnp.where(mask, temperature * J, -jnp.inf)
            value = (jax.nn.logsumexp(scaled) - jnp.log(count)) / temperature
        if constrained:
            value = value + mu * jnp.sum(jnp.where(mask, V, 0.0))
        return value

    return loss


def worst_example_fn(problem: Problem) -> Callable[[Theta, jax.Array, jax.Array], jax.Array]:
    """(theta, examples, mask) -> the exact robustness of theta, worst over the masked
    examples, and never above any hard constraint's exact margin there (NaN counts as -inf):
    positive only if the spec and every constraint hold on every example."""
    if problem.has_constraints and problem.values_exact is not None:
        def combined(th: Theta, chi: jax.Array) -> jax.Array:
            v = problem.values_exact(th, chi)
            margin = jnp.min(v[1:])  # a constraint holds at margin >= 0 (the spec needs > 0)
            return jnp.where(margin >= 0, v[0], jnp.minimum(v[0], margin))

        exact = jax.vmap(combined, in_axes=(None, 0))
    else:
        exact = jax.vmap(problem.rho_exact, in_axes=(None, 0))

    def worst(theta: Theta, examples: jax.Array, mask: jax.Array) -> jax.Array:
        rho = exact(theta, examples)
        rho = jnp.where(jnp.isnan(rho), -jnp.inf, rho)
        return jnp.min(jnp.where(mask, rho, jnp.inf))

    return worst


class MultiStart:
    """The compiled batch program: (starts, examples, mask, ks) -> (optimised starts, scores).

    Every start runs one projected-Adam scan per continuation stage (k traced, so one program
    serves every stage and every call); the batch is vmapped, the stages a ``lax.scan``.
    """

    def __init__(self, problem: Problem, settings: SearchSettings) -> None:
        loss = loss_at(problem, settings.objective, settings.temperature)
        lower, upper = problem.theta_bounds()
        run = projected_adam(loss, lower, upper, iterations=int(settings.iterations),
                             learning_rate=settings.learning_rate)
        batched = jax.vmap(run, in_axes=(0, None, None, None))
        worst = jax.vmap(worst_example_fn(problem), in_axes=(0, None, None))

        def program(starts: Theta, examples: jax.Array, mask: jax.Array, ks: jax.Array):
            def stage(thetas: Theta, k: jax.Array):
                return batched(thetas, examples, mask, k).theta, None

            final, _ = jax.lax.scan(stage, starts, ks)
            return final, worst(final, examples, mask)

        self._program = jax.jit(program)

    def __call__(self, starts: Theta, examples: jax.Array, mask: jax.Array,
                 ks: jax.Array) -> tuple[Theta, np.ndarray]:
        final, scores = self._program(starts, examples, mask, ks)
        return final, np.asarray(scores)


def draw_starts(
    design: DesignSpace, theta0: Theta, count: int, rng: np.random.Generator,
    *, include_init: bool = True,
) -> tuple[dict[str, np.ndarray], list[str]]:
    """``count`` starting designs stacked along a new first axis, and the kind of each.

    The first is the initial design (if ``include_init``); the others cycle through
    ``random`` (every entry uniform in its box), ``constant`` (one uniform row held at every
    knot) and ``near`` (the initial design plus a uniform step of up to 10 % of the box). A
    tracking design's gain K stays at its initial value (a random gain rarely stabilises).
    Infinite box sides are replaced by the initial value plus or minus 1.
    """
    kinds = (["init"] if include_init else []) + [
        DRAWN_KINDS[i % len(DRAWN_KINDS)] for i in range(count - int(include_init))]
    out: dict[str, np.ndarray] = {}
    for key, init in theta0.items():
        init = np.asarray(init, float)
        lo = np.where(np.isfinite(design.lower[key]), design.lower[key], init - 1.0)
        hi = np.where(np.isfinite(design.upper[key]), design.upper[key], init + 1.0)
        rows = []
        for kind in kinds:
            if kind == "init" or key == "K":
                rows.append(init)
            elif kind == "random":
                rows.append(rng.uniform(lo, hi))
            elif kind == "constant":
                row = rng.uniform(lo[0], hi[0])
                rows.append(np.clip(np.broadcast_to(row, init.shape), lo, hi))
            else:
                step = rng.uniform(-NEAR, NEAR, size=init.shape) * (hi - lo)
                rows.append(np.clip(init + step, lo, hi))
        out[key] = np.stack(rows)
    return out, kinds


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
               mip: MipSeedReport | None = None) -> SearchReport:
        return SearchReport(settings.mode, ran, reason, count, schedule, int(settings.iterations),
                            scores, winner, mip, time.perf_counter() - start, gate[0])

    if settings.mode == "off":
        return Start(theta0, None, report(False, "off: the planner starts from the initial "
                                          "design", [StartScore(0, "local", math.nan)], 0))
    # The gate: the initial design's local optimum for the nominal chi alone (the same
    # compiled optimiser, the nominal chi in slot 0 and a one-hot mask).
    nominal = jnp.asarray(problem.chi.nominal, examples.dtype)
    gate_examples = examples.at[0].set(nominal)
    gate_mask = jnp.arange(examples.shape[0]) == 0
    same = count == 1 and bool(np.asarray(mask)[0]) and bool(jnp.all(examples[0] == nominal))
    # a few calls per plan: compile time is what counts; kept for the process
    score = kept(problem, ("gate-score",), lambda: jit_once(worst_example_fn(problem)))
    local = optimizer(theta0, gate_examples, gate_mask)
    local_nominal = _finite_or_minus_inf(score(local.theta, gate_examples, gate_mask))
    gate[0] = local_nominal
    if settings.mode == "auto" and local_nominal > 0:
        reason = (f"not needed: the initial design's local optimum for the nominal chi "
                  f"satisfies it (exact robustness {local_nominal:.6g})")
        rho = local_nominal if same else math.nan
        if same:  # the gate was round 1's optimisation
            return Start(local.theta, local, report(False, reason, [StartScore(0, "local", rho)],
                                                    0))
        return Start(theta0, None, report(False, reason, [StartScore(0, "init", rho)], 0))
    local_rho = _finite_or_minus_inf(score(local.theta, examples, mask))
    scores = [StartScore(0, "local", local_rho)]
    thetas: list[Theta] = [local.theta]
    results: list[ThetaResult | None] = [local if same else None]

    # The mixed-integer seed first, where it applies: it is global over the disjuncts and
    # cheap on the small linear problems where the local optimum fails; the multi-start
    # batch then runs only if the seed did not already satisfy every example.
    mip_report = None
    if settings.mip_seed == "on" or (settings.mip_seed == "auto" and local_rho <= 0):
        mip_report, candidate = _mip_seed(problem, settings, theta0, examples, mask,
                                          optimizer, score, seed)
        if candidate is not None:
            theta_mip, result_mip, rho_mip = candidate
            scores.append(StartScore(len(scores), "mip", rho_mip))
            thetas.append(theta_mip)
            results.append(result_mip)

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
        batch = {k: jnp.asarray(v, dtype) for k, v in drawn.items()}
        multi = kept(problem, ("multistart", settings.objective, settings.temperature,
                               int(settings.iterations), settings.learning_rate),
                     lambda: MultiStart(problem, settings))
        final, batch_rho = multi(batch, examples, mask, jnp.asarray(schedule, dtype))
        for i, kind in enumerate(kinds):
            scores.append(StartScore(len(scores), kind, _finite_or_minus_inf(batch_rho[i])))
            thetas.append({k: v[i] for k, v in final.items()})
            results.append(None)

    rhos = np.asarray([s.rho for s in scores])
    winner = int(np.argmax(rhos))  # the first of equals: the local optimum wins ties
    reason = (f"the initial design's local optimum for the nominal chi violates it (exact "
              f"robustness {local_nominal:.6g})")
    if settings.mode == "always":
        reason = f"always (that local optimum's nominal robustness: {local_nominal:.6g})"
    return Start(thetas[winner], results[winner],
                 report(ran, reason, scores, winner, mip_report))


def _mip_seed(
    problem: Problem,
    settings: SearchSettings,
    theta0: Theta,
    examples: jax.Array,
    mask: jax.Array,
    optimizer: OptimizerFn,
    score: Callable[[Theta, jax.Array, jax.Array], jax.Array],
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
    from .mip import check_encodable, solve_mip

    try:
        # a seed: quadratic costs are left to the optimiser that polishes it
        check_encodable(mission, ignore_quadratic=True)
        solved = solve_mip(mission, problem.chi.nominal[None], time_limit=settings.mip_time_limit,
                           facets=settings.mip_facets, seed=seed, ignore_quadratic=True,
                           surrogates=True, relative_gap=0.1,  # a seed needs no proof
                           constraint_slack=_seed_slack(problem, theta0, settings))
    except SpecError as err:
        return skipped(f"the spec or design is not MIP-encodable: {err.message}")
    report = solved.report
    if not report.has_solution:
        return MipSeedReport(True, report.status, "no solution within the time limit",
                             time.perf_counter() - t0, math.nan), None
    dtype = examples.dtype
    raw = {k: jnp.asarray(v, dtype) for k, v in solved.theta.items()}
    raw_rho = _finite_or_minus_inf(score(raw, examples, mask))
    polished = optimizer(raw, examples, mask)
    polished_rho = _finite_or_minus_inf(score(polished.theta, examples, mask))
    note = (f"nominal MILP {report.status} in {report.solver_seconds:.1f} s (claimed robustness "
            f"{report.claimed_rho:.6g}); polished by the optimiser: {polished_rho:.6g}")
    out = MipSeedReport(True, report.status, note, time.perf_counter() - t0, raw_rho)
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


def _finite_or_minus_inf(value: object) -> float:
    v = float(np.asarray(value))
    return -math.inf if math.isnan(v) else v
