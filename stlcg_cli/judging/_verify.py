"""Checking a finished plan exactly: at the nominal chi, at a given chi and at random samples.

``verify_plan`` evaluates the plan's exact robustness (and the smooth one it was optimised
for), every named formula and every hard constraint's margin at the nominal chi, optionally at
one given chi, and at uniform random samples of the chi box; it reports the worst sample, when
along the trace it comes closest to failing, the worst case per formula, and (with a budget)
the certifier's verdict over the whole box. ``verify_document`` is the JSON report.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..certify import CertifyResult, certify_document, certify_plan, check_budget
from ..errors import SpecError
from ..limits import check_batch, check_count, check_seed
from ..mission.simulate import table_names
from ..mission.spaces import chi_from_values, theta_arrays
from ..problem import make_problem, sample_uniform
from ..reports.outcomes import Outcome
from ..verdicts import Verdict, verdict_of
from ._outcomes import outcomes_document, verdict, verdicts, worst_outcomes
from ._planfile import LoadedPlan

#: ``progress(boxes, lower, upper)`` of the certifier's branch and bound.
BoxProgress = Callable[[int, float, float], None]


def plan_smoothing(loaded: LoadedPlan) -> float:
    """The smoothing k the plan was optimised with (its settings; 1000 if not recorded)."""
    settings = loaded.document.get("settings", {})
    return float(settings.get("smoothing", 1000.0) if isinstance(settings, dict) else 1000.0)


@dataclass(frozen=True)
class CertifyBudget:
    """How long the certifier may search: most boxes, target gap, seconds."""

    max_boxes: int = 20000
    tolerance: float = 0.0
    time_limit: float = 60.0

    def check(self) -> None:
        """SpecError for a budget that makes no sense."""
        check_budget(self.max_boxes, self.tolerance, self.time_limit)


@dataclass(frozen=True)
class PointCheck:
    """The exact and smooth robustness, each named formula and each constraint's margin at
    one chi (``label``: nominal or given)."""

    label: str
    chi: np.ndarray
    rho_exact: float
    rho_smooth: float
    formulas: Mapping[str, float]
    constraints: Mapping[str, float]

    @property
    def satisfied(self) -> bool:
        """The spec's robustness is > 0 and every constraint's margin >= 0."""
        return bool(self.rho_exact > 0 and all(v >= 0 for v in self.constraints.values()))


@dataclass(frozen=True)
class ConstraintSamples:
    """One hard constraint over the random samples: its lowest margin, where and when."""

    name: str
    min: float
    fraction_satisfied: float
    worst_index: int
    worst_chi: Mapping[str, float]
    time: float
    step: int


@dataclass(frozen=True)
class SampleSummary:
    """The exact robustness over ``count`` uniform random chi drawn with ``seed``."""

    count: int
    seed: int
    min: float
    mean: float
    fraction_satisfied: float
    worst_index: int
    worst_chi: Mapping[str, float]
    worst_formulas: Mapping[str, float]
    closest_time: float  # where the spec's trace is lowest on the worst sample (s)
    constraints: tuple[ConstraintSamples, ...]

    @property
    def satisfied(self) -> bool:
        """Every sample satisfies the spec and every constraint."""
        return self.min > 0 and all(c.min >= 0 for c in self.constraints)


@dataclass(frozen=True)
class VerifyReport:
    """What ``verify_plan`` found.

    ``verdict``: violated if any evaluated chi violates the spec or a constraint (or the
    certifier refutes it); otherwise the certifier's verdict when it ran, else satisfied.
    """

    mission: str
    points: tuple[PointCheck, ...]
    samples: SampleSummary | None
    worst: tuple[Outcome, ...]
    certify: CertifyResult | None
    verdict: Verdict

    @property
    def satisfied(self) -> bool:
        """No evaluated chi violates the plan and the certifier did not refute it."""
        return self.verdict != Verdict.VIOLATED


def check_verify_options(samples: int, seed: int) -> None:
    """SpecError (exit 2) for a sample count or seed out of range, before any work."""
    if samples < 0:
        raise SpecError(f"--samples must be >= 0, got {samples}")
    check_count("samples", samples, option="--samples")
    check_seed(seed)


def verify_plan(
    loaded: LoadedPlan,
    *,
    given: Mapping[str, float] | None = None,
    samples: int = 1000,
    seed: int = 0,
    allow_outside: bool = False,
    certify: CertifyBudget | None = None,
    progress: BoxProgress | None = None,
) -> VerifyReport:
    """Check ``loaded`` exactly at the nominal chi, at ``given`` (others nominal; must lie
    in the box unless ``allow_outside``) and at ``samples`` uniform random chi; with a
    ``certify`` budget, also run the certifier over the whole box (``progress`` is its
    callback). SpecError for bad arguments."""
    import jax
    import jax.numpy as jnp

    from ..mission.simulate import formula_fn, rollout_fn

    check_verify_options(samples, seed)
    if certify is not None:
        certify.check()
    mission = loaded.mission
    smoothing = plan_smoothing(loaded)
    problem = make_problem(mission, smoothing)
    space = problem.chi
    checks: list[tuple[str, np.ndarray]] = [("nominal", space.nominal)]
    if given:
        checks.append(("given", chi_from_values(space, dict(given), allow_outside=allow_outside,
                                                where="--chi")))
    check_batch(samples, mission.steps + 1, len(table_names(mission)), "verify --samples")
    rng = np.random.default_rng(seed)
    random_chis = sample_uniform(space, rng, samples)
    theta = theta_arrays(loaded.theta)
    exact = jax.jit(jax.vmap(problem.rho_exact, in_axes=(None, 0)))
    smooth = jax.jit(jax.vmap(problem.rho_smooth, in_axes=(None, 0)))
    named = jax.jit(jax.vmap(problem.formulas_exact, in_axes=(None, 0)))
    margins = jax.jit(jax.vmap(problem.constraints_exact, in_axes=(None, 0)))
    cnames = list(problem.constraint_names)
    fixed = jnp.asarray(np.stack([c for _, c in checks]))
    fixed_margins = np.asarray(margins(theta, fixed)).reshape(len(checks), len(cnames))
    fixed_rho = np.asarray(exact(theta, fixed))
    from ..mission.nan import check_robustness

    for i, (label, _) in enumerate(checks):  # NaN is no verdict: exit 3, located
        check_robustness(mission, theta, fixed[i], fixed_rho[i], f"the {label} robustness")
    fixed_smooth = np.asarray(smooth(theta, fixed))
    fixed_named = np.asarray(named(theta, fixed))
    points = tuple(
        PointCheck(label, chi, float(fixed_rho[i]), float(fixed_smooth[i]),
                   dict(zip(mission.formulas, fixed_named[i].tolist())),
                   dict(zip(cnames, fixed_margins[i].tolist())))
        for i, (label, chi) in enumerate(checks)
    )
    all_chis, all_rho, all_named = np.asarray(fixed), fixed_rho, fixed_named
    summary = None
    if samples:
        rho = np.asarray(exact(theta, jnp.asarray(random_chis)))
        if np.isnan(rho).any():
            bad = int(np.flatnonzero(np.isnan(rho))[0])
            check_robustness(mission, theta, random_chis[bad], rho[bad],
                             f"the robustness of random sample {bad}")
        worst = int(np.argmin(rho))
        wchi = random_chis[worst]
        rollout = rollout_fn(mission)
        spec_trace = formula_fn(mission, at="all")
        trace = jax.jit(lambda t, c: spec_trace(rollout(t, c).table))(theta, jnp.asarray(wchi))
        closest = int(np.argmin(np.asarray(trace)))
        per: list[ConstraintSamples] = []
        if cnames:
            sample_margins = np.asarray(margins(theta, jnp.asarray(random_chis)))
            traces = jax.jit(problem.constraint_traces)
            for j, cname in enumerate(cnames):
                w = int(np.argmin(sample_margins[:, j]))
                step = int(np.argmin(np.asarray(traces(theta, jnp.asarray(random_chis[w])))[j]))
                per.append(ConstraintSamples(
                    cname, float(sample_margins[w, j]),
                    float(np.mean(sample_margins[:, j] >= 0)), w,
                    dict(zip(space.names, random_chis[w].tolist())), step * mission.dt, step))
        summary = SampleSummary(
            count=samples, seed=seed, min=float(rho.min()), mean=float(rho.mean()),
            fraction_satisfied=float(np.mean(rho > 0)), worst_index=worst,
            worst_chi=dict(zip(space.names, wchi.tolist())),
            worst_formulas=dict(zip(mission.formulas, np.asarray(
                named(theta, jnp.asarray(wchi[None])))[0].tolist())),
            closest_time=closest * mission.dt, constraints=tuple(per))
        all_chis = np.concatenate([all_chis, random_chis])
        all_rho = np.concatenate([all_rho, rho])
        all_named = np.concatenate([all_named, np.asarray(named(theta, jnp.asarray(
            random_chis)))])
    how = (f"worst of the nominal chi{', the given chi' if given else ''} and {samples} "
           f"uniform random chi (seed {seed})")
    outcomes = worst_outcomes(loaded, theta, space.names, all_chis, all_rho,
                              all_named.reshape(len(all_rho), -1), how=how)
    ok = all(p.satisfied for p in points) and (summary is None or summary.satisfied)
    answer = verdict_of(ok)
    certified = None
    if certify is not None:
        certified = certify_plan(mission, theta, max_boxes=certify.max_boxes,
                                 tolerance=certify.tolerance, time_limit=certify.time_limit,
                                 seed=seed, smoothing=smoothing, progress=progress)
        if ok:
            answer = certified.verdict
    return VerifyReport(mission.name, points, summary, tuple(outcomes), certified, answer)


def verify_document(report: VerifyReport, plan: str) -> dict[str, Any]:
    """Plain JSON data: each point, the samples' summary, the worst cases, the verdict."""
    doc: dict[str, Any] = {"plan": plan, "mission": report.mission, "points": {}}
    for p in report.points:
        doc["points"][p.label] = {
            "rho_exact": p.rho_exact,
            "rho_smooth": p.rho_smooth,
            "smooth_minus_exact": p.rho_smooth - p.rho_exact,
            "satisfied": p.satisfied,
            "formulas": dict(p.formulas),
            "constraints": dict(p.constraints),
            "verdicts": {"exact": verdict(p.rho_exact), "smooth": verdict(p.rho_smooth),
                         "formulas": verdicts(p.formulas)},
        }
    s = report.samples
    if s is not None:
        doc["samples"] = {
            "count": s.count,
            "seed": s.seed,
            "min": s.min,
            "mean": s.mean,
            "fraction_satisfied": s.fraction_satisfied,
            "worst_index": s.worst_index,
            "worst_chi": dict(s.worst_chi),
            "worst_formulas": dict(s.worst_formulas),
            "closest_time": s.closest_time,
            "closest_time_note": "time at which the spec's robustness trace is lowest on "
                                 "the worst sample",
            "verdicts": {"min": verdict(s.min), "worst_formulas": verdicts(s.worst_formulas)},
        }
        if s.constraints:
            doc["samples"]["constraints"] = {
                c.name: {"min": c.min, "fraction_satisfied": c.fraction_satisfied,
                         "worst_index": c.worst_index, "worst_chi": dict(c.worst_chi),
                         "time": c.time, "step": c.step}
                for c in s.constraints
            }
    doc["worst"] = outcomes_document(report.worst)
    doc["satisfied"] = report.satisfied
    if report.certify is not None:
        doc["certify"] = certify_document(report.certify)
    return doc
