"""`stlplan verify PLAN`: exact robustness at nominal, at given chi and over random samples."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .ci import GithubOption, JunitOption, Reporter, reporting
from .exits import OK, VIOLATED, handle_errors


def theta_arrays(theta):
    import jax.numpy as jnp

    return {k: jnp.asarray(v, jnp.float64) for k, v in theta.items()}


@handle_errors
def verify(
    plan_file: Annotated[Path, typer.Argument(metavar="PLAN", help="Plan file (JSON).")],
    chi: Annotated[list[str] | None, typer.Option("--chi", help="NAME=VALUE to check as well "
                   "(repeatable; the others nominal).")] = None,
    samples: Annotated[int, typer.Option(help="Uniform random chi to check.")] = 1000,
    seed: Annotated[int, typer.Option("--seed", help="Random seed.")] = 0,
    allow_outside: Annotated[bool, typer.Option("--allow-outside", help="Accept --chi values "
                             "outside their boxes.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print the report as JSON.")] = False,
    certify: Annotated[bool, typer.Option("--certify", help="Also prove or refute the spec "
                       "over the whole chi box (as `stlplan certify`).")] = False,
    max_boxes: Annotated[int, typer.Option("--max-boxes", help="With --certify: most boxes "
                                           "to bound.")] = 20000,
    time_limit: Annotated[float, typer.Option("--time-limit", help="With --certify: seconds "
                                              "before giving up.")] = 60.0,
    junit: JunitOption = None,
    github: GithubOption = False,
) -> None:
    """Check the plan exactly. Exit 0 if every evaluated chi satisfies the spec, 1 if not.

    With --certify: exit 0 only if certified, 1 if any chi violates it, 4 if inconclusive.
    """
    with reporting("verify", junit, github, as_json=as_json, subject=str(plan_file)) as rep:
        _verify(rep, plan_file, chi, samples, seed, allow_outside, as_json, certify, max_boxes,
                time_limit)


def _verify(
    rep: Reporter,
    plan_file: Path,
    chi: list[str] | None,
    samples: int,
    seed: int,
    allow_outside: bool,
    as_json: bool,
    certify: bool,
    max_boxes: int,
    time_limit: float,
) -> None:
    """The body of `verify`, reporting its cases to ``rep``."""
    from ..errors import SpecError
    from ..limits import check_count

    if samples < 0:
        raise SpecError(f"--samples must be >= 0, got {samples}")
    check_count("samples", samples, option="--samples")
    if seed < 0:
        raise SpecError(f"--seed must be a non-negative integer, got {seed}")
    if certify:
        from .certify_cmd import check_budget

        check_budget(max_boxes, 0.0, time_limit)
    from .jaxsetup import init_jax
    from .simulate_cmd import parse_assignments

    init_jax(x64=True)
    import jax
    import jax.numpy as jnp
    import numpy as np

    from ..mission.simulate import formula_fn, rollout_fn
    from ..mission.spaces import chi_from_values
    from ..mission.traps import mission_warnings
    from ..planning.outcomes import (
        certify_outcomes,
        outcomes_document,
        plan_locations,
        verdict,
        verdicts,
        worst_outcomes,
    )
    from ..planning.planfile import load_plan
    from ..planning.problem import make_problem, sample_uniform
    from ..reports.outcomes import outcome_cases

    loaded = load_plan(plan_file)
    mission = loaded.mission
    smoothing = float(loaded.document.get("settings", {}).get("smoothing", 1000.0))
    problem = make_problem(mission, smoothing)
    space = problem.chi
    given = parse_assignments(chi or [])
    checks = [("nominal", space.nominal)]
    if given:
        checks.append(("given", chi_from_values(space, given, allow_outside=allow_outside,
                                                where="--chi")))
    from ..limits import check_batch
    from ..mission.simulate import table_names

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

    for i, (label, _) in enumerate(checks):
        check_robustness(mission, theta, fixed[i], fixed_rho[i], f"the {label} robustness")
    fixed_smooth = np.asarray(smooth(theta, fixed))
    fixed_named = np.asarray(named(theta, fixed))
    report: dict = {"plan": str(plan_file), "mission": mission.name, "points": {}}
    for i, (label, _) in enumerate(checks):
        report["points"][label] = {
            "rho_exact": float(fixed_rho[i]),
            "rho_smooth": float(fixed_smooth[i]),
            "smooth_minus_exact": float(fixed_smooth[i] - fixed_rho[i]),
            "satisfied": bool(fixed_rho[i] > 0 and np.all(fixed_margins[i] >= 0)),
            "formulas": dict(zip(mission.formulas, fixed_named[i].tolist())),
            "constraints": dict(zip(cnames, fixed_margins[i].tolist())),
        }
    for label, _ in checks:
        point = report["points"][label]
        point["verdicts"] = {"exact": verdict(point["rho_exact"]),
                             "smooth": verdict(point["rho_smooth"]),
                             "formulas": verdicts(point["formulas"])}
    ok = bool(np.all(fixed_rho > 0)) and bool(np.all(fixed_margins >= 0))
    all_chis, all_rho, all_named = np.asarray(fixed), fixed_rho, fixed_named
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
        report["samples"] = {
            "count": samples,
            "seed": seed,
            "min": float(rho.min()),
            "mean": float(rho.mean()),
            "fraction_satisfied": float(np.mean(rho > 0)),
            "worst_index": worst,
            "worst_chi": dict(zip(space.names, wchi.tolist())),
            "worst_formulas": dict(zip(mission.formulas, np.asarray(
                named(theta, jnp.asarray(wchi[None])))[0].tolist())),
            "closest_time": closest * mission.dt,
            "closest_time_note": "time at which the spec's robustness trace is lowest on "
                                 "the worst sample",
        }
        report["samples"]["verdicts"] = {
            "min": verdict(report["samples"]["min"]),
            "worst_formulas": verdicts(report["samples"]["worst_formulas"]),
        }
        ok = ok and bool(np.all(rho > 0))
        if cnames:
            sample_margins = np.asarray(margins(theta, jnp.asarray(random_chis)))
            traces = jax.jit(problem.constraint_traces)
            per: dict = {}
            for j, cname in enumerate(cnames):
                w = int(np.argmin(sample_margins[:, j]))
                step = int(np.argmin(np.asarray(traces(theta, jnp.asarray(random_chis[w])))[j]))
                per[cname] = {
                    "min": float(sample_margins[w, j]),
                    "fraction_satisfied": float(np.mean(sample_margins[:, j] >= 0)),
                    "worst_index": w,
                    "worst_chi": dict(zip(space.names, random_chis[w].tolist())),
                    "time": step * mission.dt,
                    "step": step,
                }
            report["samples"]["constraints"] = per
            ok = ok and bool(np.all(sample_margins >= 0))
        all_chis = np.concatenate([all_chis, random_chis])
        all_rho = np.concatenate([all_rho, rho])
        all_named = np.concatenate([all_named, np.asarray(named(theta, jnp.asarray(
            random_chis)))])
    how = (f"worst of the nominal chi{', the given chi' if given else ''} and {samples} "
           f"uniform random chi (seed {seed})")
    outcomes = worst_outcomes(loaded, theta, space.names, all_chis, all_rho,
                              all_named.reshape(len(all_rho), -1), how=how)
    report["worst"] = outcomes_document(outcomes)
    report["satisfied"] = ok
    code = OK if ok else VIOLATED
    if certify:
        from ..certify import certify_document
        from .certify_cmd import VERDICT_CODES, run_certify

        result = run_certify(loaded, max_boxes=max_boxes, tolerance=0.0, time_limit=time_limit,
                             seed=seed, quiet=as_json)
        report["certify"] = certify_document(result)
        if code == OK:
            code = VERDICT_CODES[result.verdict]
        report["satisfied"] = ok and result.verdict != "violated"
        cert_outcomes = certify_outcomes(report["certify"])
    else:
        cert_outcomes = []
    locations = plan_locations(loaded)
    rep.warn(mission_warnings(mission))
    rep.add(str(plan_file), outcome_cases(outcomes, f"stlplan.verify.{mission.name}", locations)
            + outcome_cases(cert_outcomes, f"stlplan.certify.{mission.name}", locations),
            mission=mission.name, plan=str(plan_file), samples=samples, seed=seed)
    from ..io import dumps

    if as_json:
        print(dumps(report), end="")
    else:
        for label, point in report["points"].items():
            verdict = "satisfied" if point["satisfied"] else "VIOLATED"
            print(f"{label}: exact robustness {point['rho_exact']:.6g} ({verdict}), smooth "
                  f"{point['rho_smooth']:.6g}")
            for name, value in point["formulas"].items():
                print(f"  {value:>12.6g}  {name}")
            for name, value in point["constraints"].items():
                held = "holds" if value >= 0 else "VIOLATED"
                print(f"  {value:>12.6g}  constraint {name} ({held})")
        if samples:
            s = report["samples"]
            print(f"{s['count']} random chi: min {s['min']:.6g}, mean {s['mean']:.6g}, "
                  f"{100 * s['fraction_satisfied']:.1f}% satisfied; worst is sample "
                  f"{s['worst_index']}, closest to failing at t = {s['closest_time']:g} s")
            for name, c in s.get("constraints", {}).items():
                print(f"  constraint {name}: min margin {c['min']:.6g}, "
                      f"{100 * c['fraction_satisfied']:.1f}% hold; worst is sample "
                      f"{c['worst_index']} at t = {c['time']:g} s")
        if certify:
            from .certify_cmd import summary_lines

            print("certify: " + "\n".join(summary_lines(report["certify"])))
    raise typer.Exit(code)
