"""`stlplan verify PLAN`: exact robustness at nominal, at given chi and over random samples."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from .ci import GithubOption, JunitOption, Reporter, reporting
from .exits import exit_with, handle_errors

if TYPE_CHECKING:
    from ..judging import VerifyReport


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
    from ..io import dumps
    from ..jaxsetup import init_jax
    from ..judging import (
        CertifyBudget,
        certify_constraint_outcomes,
        certify_outcomes,
        check_verify_options,
        constraint_outcomes,
        load_plan,
        plan_locations,
        verify_document,
        verify_plan,
    )
    from ..mission.traps import mission_warnings
    from ..reports.outcomes import constraint_case, outcome_cases
    from ._common import box_progress, certify_summary_lines, parse_assignments

    check_verify_options(samples, seed)
    given = parse_assignments(chi or [])
    budget = CertifyBudget(max_boxes=max_boxes, time_limit=time_limit) if certify else None
    if budget is not None:
        budget.check()
    init_jax(x64=True)
    loaded = load_plan(plan_file)
    with box_progress(as_json) as update:
        result = verify_plan(loaded, given=given, samples=samples, seed=seed,
                             allow_outside=allow_outside, certify=budget, progress=update)
    report = verify_document(result, str(plan_file))
    mission = loaded.mission
    cert_outcomes = certify_outcomes(report["certify"]) if "certify" in report else []
    locations = plan_locations(loaded)
    rep.warn(mission_warnings(mission))
    rep.add(str(plan_file), outcome_cases(list(result.worst), f"stlplan.verify.{mission.name}",
                                          locations)
            + [constraint_case(o, f"stlplan.verify.{mission.name}")
               for o in constraint_outcomes(loaded, _constraint_rows(report),
                                            how=f"{samples} random chi and the given points")]
            + outcome_cases(cert_outcomes, f"stlplan.certify.{mission.name}", locations)
            + [constraint_case(o, f"stlplan.certify.{mission.name}")
               for o in (certify_constraint_outcomes(loaded, report["certify"])
                         if "certify" in report else [])],
            mission=mission.name, plan=str(plan_file), samples=samples, seed=seed)
    if as_json:
        print(dumps(report), end="")
    else:
        for line in verify_lines(result):
            print(line)
        if certify:
            print("certify: " + "\n".join(certify_summary_lines(report["certify"])))
    raise exit_with(result.verdict)


def verify_lines(result: VerifyReport) -> list[str]:
    """The text report: each checked point, then the random samples' summary."""
    lines = []
    for point in result.points:
        verdict = "satisfied" if point.satisfied else "VIOLATED"
        lines.append(f"{point.label}: exact robustness {point.rho_exact:.6g} ({verdict}), "
                     f"smooth {point.rho_smooth:.6g}")
        lines += [f"  {value:>12.6g}  {name}" for name, value in point.formulas.items()]
        lines += [f"  {value:>12.6g}  constraint {name} ({'holds' if value >= 0 else 'VIOLATED'})"
                  for name, value in point.constraints.items()]
    s = result.samples
    if s is not None and s.count:
        lines.append(f"{s.count} random chi: min {s.min:.6g}, mean {s.mean:.6g}, "
                     f"{100 * s.fraction_satisfied:.1f}% satisfied; worst is sample "
                     f"{s.worst_index}, closest to failing at t = {s.closest_time:g} s")
        lines += [f"  constraint {c.name}: min margin {c.min:.6g}, "
                  f"{100 * c.fraction_satisfied:.1f}% hold; worst is sample {c.worst_index} "
                  f"at t = {c.time:g} s" for c in s.constraints]
    return lines


def _constraint_rows(report: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """Per hard constraint: the lowest margin over the checked points and the samples, in the
    form ``constraint_outcomes`` reads."""
    rows: dict[str, dict[str, Any]] = {}
    for point in report["points"].values():
        for name, value in point["constraints"].items():
            if name not in rows or value < rows[name]["worst_margin"]:
                rows[name] = {"worst_margin": value, "satisfied": value >= 0,
                              "chi": point.get("chi"), "time": None, "step": None}
    for name, c in report.get("samples", {}).get("constraints", {}).items():
        if name not in rows or c["min"] < rows[name]["worst_margin"]:
            rows[name] = {"worst_margin": c["min"], "satisfied": c["min"] >= 0,
                          "chi": c["worst_chi"], "time": c["time"], "step": c["step"]}
    return rows
