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
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from .._jax import jit_once
from ..errors import SpecError
from ..limits import check_count, check_smoothing
from ..mission.model import Mission
from ..mission.simulate import initial_theta
from ..mission.spaces import Theta
from ..verdicts import PlanStatus
from .constraints import check_initial_feasibility
from .falsify import Falsifier, FalsifyResult, FalsifySettings
from .mip import MipReport
from .optimize import OBJECTIVES, make_theta_optimizer
from .problem import CONSTRAINT_WEIGHT, Problem, make_problem, sample_uniform
from .programs import kept
from .search import SearchReport, SearchSettings, Start, search_start
from .search import validate as validate_search

METHODS = ("cg", "dr", "nominal", "mip")


@dataclass(frozen=True)
class PlannerSettings:
    """Every setting of a planning run (the mission's ``planner:`` block, then flags)."""

    method: str = "cg"
    initial_examples: int = 8
    max_rounds: int = 10
    smoothing: float = 1000.0
    tolerance: float = 0.1
    inner_iterations: int = 500
    learning_rate: float = 0.05
    objective: str = "mean"
    temperature: float = 10.0
    dr_examples: int = 32
    adversary_budget: int = 512
    adversary_restarts: int = 16
    adversary_iterations: int = 100
    mip_time_limit: float = 60.0
    mip_facets: int = 16
    #: mu of the exact penalty on hard-constraint violation (see ``problem.Problem``).
    constraint_weight: float = CONSTRAINT_WEIGHT
    # the global search for the starting design (see ``search``)
    search: str = "auto"
    starts: int = 16
    continuation: bool = True
    mip_seed: str = "auto"
    mip_seed_time_limit: float = 15.0

    def falsify_settings(self) -> FalsifySettings:
        return FalsifySettings(
            budget=self.adversary_budget,
            restarts=self.adversary_restarts,
            iterations=self.adversary_iterations,
        )

    def search_settings(self) -> SearchSettings:
        return SearchSettings(
            mode=self.search,
            starts=self.starts,
            continuation=self.continuation,
            mip_seed=self.mip_seed,
            mip_time_limit=self.mip_seed_time_limit,
            mip_facets=self.mip_facets,
            smoothing=self.smoothing,
            iterations=self.inner_iterations,
            learning_rate=self.learning_rate,
            objective=self.objective,
            temperature=self.temperature,
        )


#: planner: keys of a mission file, each the PlannerSettings field of the same name.
_FROM_MISSION = (
    "method",
    "initial_examples",
    "max_rounds",
    "smoothing",
    "tolerance",
    "inner_iterations",
    "adversary_iterations",
    "objective",
    "dr_examples",
    "mip_time_limit",
    "mip_facets",
    "search",
    "starts",
    "continuation",
    "mip_seed",
    "mip_seed_time_limit",
)


def settings_for(mission: Mission, overrides: Mapping[str, Any] | None = None) -> PlannerSettings:
    """Defaults, then the mission's planner block, then explicit overrides (None = unset)."""
    values: dict[str, Any] = {}
    for key in _FROM_MISSION:
        if key in mission.planner:
            values[key] = mission.planner[key]
    for key, value in (overrides or {}).items():
        if value is not None:
            values[key] = value
    settings = replace(PlannerSettings(), **values)
    if settings.method not in METHODS:
        raise SpecError(f"method must be one of {', '.join(METHODS)}, got '{settings.method}'")
    if settings.objective not in OBJECTIVES:
        raise SpecError(f"objective must be one of {', '.join(OBJECTIVES)}, "
                        f"got '{settings.objective}'")
    for name in ("initial_examples", "max_rounds", "inner_iterations", "dr_examples",
                 "adversary_budget", "adversary_restarts", "adversary_iterations"):
        label = _setting_label(name)
        if int(getattr(settings, name)) < 1:
            raise SpecError(f"{label} must be at least 1, got {getattr(settings, name)}")
        check_count(name, int(getattr(settings, name)), option=label)
    if not settings.mip_time_limit > 0:
        raise SpecError(f"{_setting_label('mip_time_limit')} must be positive, got "
                        f"{settings.mip_time_limit}")
    if int(settings.mip_facets) < 4:
        raise SpecError(f"{_setting_label('mip_facets')} must be at least 4, got "
                        f"{settings.mip_facets}")
    check_smoothing(float(settings.smoothing), _setting_label("smoothing"))
    if not (settings.constraint_weight > 0 and math.isfinite(settings.constraint_weight)):
        raise SpecError(f"constraint_weight must be a positive number, got "
                        f"{settings.constraint_weight}")
    if int(settings.starts) < 1:
        raise SpecError(f"{_setting_label('starts')} must be at least 1, got {settings.starts}")
    validate_search(settings.search_settings())
    check_count("starts", int(settings.starts), option=_setting_label("starts"))
    return settings


#: The `stlplan plan` option of each planner setting that has one.
_OPTIONS = {"initial_examples": "--initial-examples", "max_rounds": "--max-rounds",
            "inner_iterations": "--inner-iterations", "dr_examples": "--dr-examples",
            "smoothing": "--smoothing", "mip_time_limit": "--time-limit",
            "mip_facets": "--facets", "starts": "--starts"}


def _setting_label(name: str) -> str:
    """A planner setting as messages name it: the mission's key and its option, if any."""
    option = _OPTIONS.get(name)
    where = option or "the mission's planner block"
    return f"planner setting {name} ({where})"


@dataclass
class Round:
    """What one round of the loop did."""

    round: int
    objective: float
    worst_chi: np.ndarray
    worst_rho: float
    worst_rho_smooth: float
    examples: int
    seconds: float
    worst_margin: float = math.inf  # the lowest hard-constraint margin found (inf: none)


@dataclass
class PlanResult:
    """The outcome of a planning run (serialised by ``planfile``)."""

    mission: Mission
    settings: PlannerSettings
    seed: int
    theta: Theta
    examples: np.ndarray
    counterexample: np.ndarray  # bool per example
    history: list[Round]
    worst: FalsifyResult
    worst_formulas: np.ndarray
    effort_nominal: float
    rho_nominal: float
    compile_seconds: float
    optimise_seconds: float
    total_seconds: float
    status: PlanStatus  # robust (the worst case found satisfies the spec) | not-robust | failed
    notes: list[str] = field(default_factory=list)
    mip: MipReport | None = None  # the mixed-integer solve, for method mip
    #: The cost terms at the nominal chi: effort (N s), and the weighted effort, state, input,
    #: terminal and total cost (see ``cost_terms``).
    cost: dict[str, float] = field(default_factory=dict)
    search: SearchReport | None = None  # the global search for the starting design

    @property
    def succeeded(self) -> bool:
        return self.status == PlanStatus.ROBUST


ProgressFn = Callable[[Round], None]


def plan(
    mission: Mission,
    settings: PlannerSettings,
    seed: int = 0,
    progress: ProgressFn | None = None,
    *,
    mip_examples: np.ndarray | None = None,
    mip_gain: np.ndarray | None = None,
) -> PlanResult:
    """Run the chosen method on the mission; see the module docstring.

    ``mip_examples`` (rows of chi, default the nominal one) and ``mip_gain`` (default the
    mission's initial K) are for method mip only.
    """
    if settings.method == "mip":
        return _plan_mip(mission, settings, seed, progress, mip_examples, mip_gain)
    start = time.perf_counter()
    check_initial_feasibility(mission)
    rng = np.random.default_rng(seed)
    problem = problem_for(mission, settings)
    space = problem.chi
    dtype = jnp.float64 if jax.config.jax_enable_x64 else jnp.float32
    theta = initial_theta(mission, dtype)
    # Without exogenous parameters there is one chi (of size 0): plan it as the nominal
    # method does, whatever the method asked for.
    single = settings.method != "cg" or space.size == 0

    if space.size == 0:
        first = space.nominal[None]
        capacity, rounds = 1, 1
    elif settings.method == "cg":
        first = sample_uniform(space, rng, settings.initial_examples)
        capacity = settings.initial_examples + settings.max_rounds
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
    mask0 = jnp.asarray(np.arange(capacity) < count)
    examples0 = jnp.asarray(buffer, dtype)
    # Compiled once per process for a mission and these settings (see ``programs``).
    optimizer = kept(problem, ("optimizer", settings.inner_iterations, settings.learning_rate,
                               settings.objective, settings.temperature, capacity, str(dtype)),
                     lambda: make_theta_optimizer(
                         problem,
                         iterations=settings.inner_iterations,
                         learning_rate=settings.learning_rate,
                         objective=settings.objective,
                         temperature=settings.temperature,
                     ).lower(theta, examples0, mask0).compile())
    falsifier = falsifier_for(problem, settings.falsify_settings(), theta)
    compile_seconds = time.perf_counter() - compile_start
    # The global search picks the starting design (by default only if the initial design's
    # local optimum, which round 1 would compute anyway, violates one of the first examples).
    search_begin = time.perf_counter()
    begin = search_start(problem, settings.search_settings(), theta, examples0, mask0,
                         optimizer, seed)
    theta, first_result = begin.theta, begin.result
    search_seconds = time.perf_counter() - search_begin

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
        mask = jnp.asarray(np.arange(capacity) < count)
        examples = jnp.asarray(buffer, dtype)
        if r == 1 and first_result is not None:  # the search already optimised round 1
            result = first_result
        else:
            result = optimizer(theta, examples, mask)
        if single:
            # One round, optimised to convergence: warm-started passes until the loss stops
            # improving, at most max_rounds of them (the most any cg run spends).
            for _ in range(settings.max_rounds - 1):
                again = optimizer(result.theta, examples, mask)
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
        learn = worst.violating_chi()
        if previous is not None and np.linalg.norm(learn - previous) <= settings.tolerance:
            notes.append(f"round {r}: the worst case repeated (within {settings.tolerance}) "
                         "while still violating the spec or a constraint; continuing")
        previous = learn
        if count < capacity:
            buffer[count] = learn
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
                jnp.asarray(buffer, dtype), jnp.asarray(np.arange(capacity) < count),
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
    # The first search ran before the loop; a second chance ran inside it.
    optimise_seconds = time.perf_counter() - optimise_start + search_seconds
    theta_finite = all(bool(np.all(np.isfinite(np.asarray(v)))) for v in theta.values())
    if not theta_finite or math.isnan(worst.rho) or np.isnan(worst.constraint_margins).any():
        status = PlanStatus.FAILED
        notes.append("the plan has non-finite values")
    else:
        status = PlanStatus.ROBUST if worst.robust else PlanStatus.NOT_ROBUST
    notes.extend(constraint_notes(worst, mission.dt))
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
    )


def problem_for(mission: Mission, settings: PlannerSettings) -> Problem:
    """The mission's problem at the settings' smoothing and constraint weight (kept for the
    process, with the programs compiled from it)."""
    return kept(mission, ("problem", settings.smoothing, settings.constraint_weight),
                lambda: make_problem(mission, settings.smoothing,
                                     constraint_weight=settings.constraint_weight))


def falsifier_for(problem: Problem, settings: FalsifySettings, theta: Theta) -> Falsifier:
    """The compiled adversary for ``problem`` and ``settings`` (kept for the process: the
    planner's rounds and a judge with the same settings share it)."""
    def build() -> Falsifier:
        falsifier = Falsifier(problem, settings)
        falsifier.warm_up(theta)
        return falsifier

    dtype = str(next(iter(theta.values())).dtype)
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


def constraint_notes(worst: FalsifyResult, dt: float) -> list[str]:
    """One note per hard constraint the adversary found violated."""
    return [
        f"constraint '{name}' is violated by {-float(margin):.6g} at t = {int(step) * dt:g} s "
        "on the adversary's worst chi for it"
        for name, margin, step in zip(worst.constraint_names, worst.constraint_margins,
                                      worst.constraint_steps)
        if margin < 0
    ]


def cost_terms(problem: Problem, theta: Theta) -> dict[str, float]:
    """The cost terms of theta at the nominal chi: ``effort`` (dt sum ||u||_1) and the
    weighted ``effort_cost``, ``state_cost``, ``input_cost``, ``terminal_cost`` and their
    ``total`` (J without the robustness term)."""
    dtype = next(iter(theta.values())).dtype
    nominal = jnp.asarray(problem.chi.nominal, dtype)
    # one small program, not an eager rollout (dozens of one-op compiles)
    report = kept(problem, ("cost-terms",), lambda: jit_once(lambda th, chi: jnp.concatenate(
        [problem.effort(th, chi)[None], problem.quadratic(th, chi)])))
    terms = report(theta, nominal)
    effort_value, state, control, terminal = (float(v) for v in np.asarray(terms))
    weighted = float(problem.mission.cost.effort_weight) * effort_value
    return {
        "effort": effort_value,
        "effort_cost": weighted,
        "state_cost": state,
        "input_cost": control,
        "terminal_cost": terminal,
        "total": weighted + state + control + terminal,
    }


def _plan_mip(
    mission: Mission,
    settings: PlannerSettings,
    seed: int,
    progress: ProgressFn | None,
    examples: np.ndarray | None,
    gain: np.ndarray | None,
) -> PlanResult:
    """One mixed-integer solve, then the falsifier's verdict on its plan."""
    from .mip import check_encodable, solve_mip

    start = time.perf_counter()
    check_encodable(mission)
    problem = make_problem(mission, settings.smoothing)
    space = problem.chi
    chis = space.nominal[None] if examples is None else np.atleast_2d(examples)
    solved = solve_mip(mission, chis, gain=gain, time_limit=settings.mip_time_limit,
                       facets=settings.mip_facets, seed=seed)
    report = solved.report
    dtype = jnp.float64 if jax.config.jax_enable_x64 else jnp.float32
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


def settings_dict(settings: PlannerSettings) -> dict[str, Any]:
    return asdict(settings)
