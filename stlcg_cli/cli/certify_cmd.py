"""`stlplan certify PLAN`: a sound lower bound on the plan's robustness over the whole chi box."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from .ci import GithubOption, JunitOption, Reporter, reporting
from .exits import INCONCLUSIVE, OK, VIOLATED, handle_errors

#: Exit code of each verdict.
VERDICT_CODES = {"certified": OK, "violated": VIOLATED, "inconclusive": INCONCLUSIVE}


def check_budget(max_boxes: int, tolerance: float, time_limit: float) -> None:
    """SpecError (exit 2) for a budget that makes no sense."""
    import math

    from ..errors import SpecError

    if max_boxes < 1:
        raise SpecError(f"--max-boxes must be at least 1, got {max_boxes}")
    from ..limits import check_count

    check_count("max_boxes", max_boxes, option="--max-boxes")
    if not (tolerance >= 0 and math.isfinite(tolerance)):
        raise SpecError(f"--tolerance must be a non-negative number, got {tolerance}")
    if not (time_limit > 0 and math.isfinite(time_limit)):
        raise SpecError(f"--time-limit must be a positive number of seconds, got {time_limit}")


def run_certify(loaded, *, max_boxes: int, tolerance: float, time_limit: float, seed: int,
                quiet: bool):
    """Run the certifier on a loaded plan, with a progress display on stderr if it is long."""
    from ..certify import certify_plan
    from .progress import box_progress
    from .verify_cmd import theta_arrays

    smoothing = float(loaded.document.get("settings", {}).get("smoothing", 1000.0))
    with box_progress(quiet) as update:
        return certify_plan(
            loaded.mission, theta_arrays(loaded.theta), max_boxes=max_boxes,
            tolerance=tolerance, time_limit=time_limit, seed=seed, smoothing=smoothing,
            progress=update,
        )


def summary_lines(doc: dict) -> list[str]:
    """The human summary of a certify document."""
    def num(x: float | None) -> str:
        return "n/a" if x is None else f"{x:.6g}"

    verdict = doc["verdict"]
    constrained = bool(doc.get("constraints"))
    holds = "the spec and every constraint hold" if constrained else "the spec holds"
    head = {"certified": f"CERTIFIED: {holds} for every chi in the box",
            "violated": "VIOLATED: a counterexample exists",
            "inconclusive": "INCONCLUSIVE: the budget ran out before a proof"}[verdict]
    lines = [
        f"{head}",
        f"  lower bound {num(doc['lower'])}, upper bound {num(doc['upper'])}, gap "
        f"{num(doc['gap'])}",
        f"  {doc['boxes']} boxes in {doc['seconds']:.1f} s ({doc['method']} bounds, stopped: "
        f"{doc['stop']})",
    ]
    lim = doc["limiting"]
    if lim["predicate"]:
        where = f" in '{lim['formula']}'" if lim["formula"] else ""
        lines.append(f"  limited by '{lim['predicate']}'{where} at t = {lim['time']:g} s")
    for name, value in doc["formulas_lower"].items():
        lines.append(f"  {num(value):>12}  {name} (lower bound on the worst box)")
    for name, c in doc.get("constraints", {}).items():
        lines.append(f"  constraint {name}: {c['verdict']}, margin lower bound {num(c['lower'])}"
                     f", upper bound {num(c['upper'])} ({c['boxes']} boxes)")
    if doc["counterexample"] is not None:
        shown = list(doc["counterexample"].items())
        lines.append("  counterexample " + ", ".join(f"{k}={v:.6g}" for k, v in shown[:12])
                     + (" ..." if len(shown) > 12 else ""))
    return lines


@handle_errors
def certify(
    plan_file: Annotated[Path, typer.Argument(metavar="PLAN", help="Plan file (JSON).")],
    max_boxes: Annotated[int, typer.Option("--max-boxes", help="Most boxes to bound in the "
                                           "branch and bound.")] = 20000,
    tolerance: Annotated[float, typer.Option("--tolerance", help="Keep tightening until "
                                             "upper - lower <= this (0: stop at the "
                                             "verdict).")] = 0.0,
    time_limit: Annotated[float, typer.Option("--time-limit", help="Seconds before giving up "
                                              "(inconclusive).")] = 60.0,
    seed: Annotated[int, typer.Option("--seed", help="Random seed (samples and the "
                                      "falsifier).")] = 0,
    output: Annotated[Path | None, typer.Option("--output", "-o", help="Write the report "
                      "(JSON).")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the report as JSON.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display.")] = False,
    junit: JunitOption = None,
    github: GithubOption = False,
) -> None:
    """Prove the plan robust over the whole chi box, or refute it.

    Exit 0 certified (spec lower bound > 0 and every constraint margin's >= 0), 1 violated (a
    counterexample), 4 inconclusive.
    """
    with reporting("certify", junit, github, as_json=as_json, subject=str(plan_file)) as rep:
        _certify(rep, plan_file, max_boxes, tolerance, time_limit, seed, output, as_json, quiet)


def _certify(rep: Reporter, plan_file: Path, max_boxes: int, tolerance: float,
             time_limit: float, seed: int, output: Path | None, as_json: bool,
             quiet: bool) -> None:
    """The body of `certify`, reporting its cases to ``rep``."""
    check_budget(max_boxes, tolerance, time_limit)
    if seed < 0:
        from ..errors import SpecError

        raise SpecError(f"--seed must be a non-negative integer, got {seed}")
    if output is not None:
        from ..io import check_output

        check_output(output, "report", inputs=[plan_file])
    from .jaxsetup import init_jax

    init_jax(x64=True)
    from ..certify import certify_document
    from ..io import dumps, write_atomic
    from ..planning.planfile import load_plan

    loaded = load_plan(plan_file)
    result = run_certify(loaded, max_boxes=max_boxes, tolerance=tolerance,
                         time_limit=time_limit, seed=seed, quiet=quiet or as_json)
    report = {
        "plan": str(plan_file),
        "mission": loaded.mission.name,
        **certify_document(result),
        "settings": {"max_boxes": max_boxes, "tolerance": tolerance, "time_limit": time_limit,
                     "seed": seed},
    }
    from ..mission.traps import mission_warnings
    from ..planning.outcomes import certify_outcomes, plan_locations
    from ..reports.outcomes import outcome_cases

    rep.warn(mission_warnings(loaded.mission))
    rep.add(str(plan_file), outcome_cases(certify_outcomes(report),
                                          f"stlplan.certify.{loaded.mission.name}",
                                          plan_locations(loaded)),
            mission=loaded.mission.name, plan=str(plan_file), verdict=result.verdict)
    if output is not None:
        write_atomic(output, dumps(report))
    if as_json:
        print(dumps(report), end="")
    else:
        print("\n".join(summary_lines(report)))
        if output is not None:
            print(f"  report written to {output}", file=sys.stderr)
    raise typer.Exit(VERDICT_CODES[result.verdict])
