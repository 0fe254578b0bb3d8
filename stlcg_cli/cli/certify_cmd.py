"""`stlplan certify PLAN`: a sound lower bound on the plan's robustness over the whole chi box."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from .ci import GithubOption, JunitOption, Reporter, reporting
from .exits import exit_with, handle_errors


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
    with reporting("certify", junit, github, as_json=as_json, subject=str(plan_file),
                   outputs={"--output": output}) as rep:
        _certify(rep, plan_file, max_boxes, tolerance, time_limit, seed, output, as_json, quiet)


def _certify(rep: Reporter, plan_file: Path, max_boxes: int, tolerance: float,
             time_limit: float, seed: int, output: Path | None, as_json: bool,
             quiet: bool) -> None:
    """The body of `certify`, reporting its cases to ``rep``."""
    from ..certify import certify_document, certify_plan, check_budget
    from ..limits import check_seed

    check_budget(max_boxes, tolerance, time_limit)
    check_seed(seed)
    if output is not None:
        from ..io import check_output

        check_output(output, "report", inputs=[plan_file], others={"--junit": rep.junit})
    from ..jaxsetup import init_jax

    init_jax(x64=True)
    from ..io import dumps, write_atomic
    from ..judging import (
        certify_constraint_outcomes,
        certify_outcomes,
        load_plan,
        plan_locations,
        plan_smoothing,
    )
    from ..mission.spaces import theta_arrays
    from ..mission.traps import mission_warnings
    from ..reports.outcomes import constraint_case, outcome_cases
    from ._common import box_progress, certify_summary_lines

    loaded = load_plan(plan_file)
    with box_progress(quiet or as_json) as update:
        result = certify_plan(loaded.mission, theta_arrays(loaded.theta), max_boxes=max_boxes,
                              tolerance=tolerance, time_limit=time_limit, seed=seed,
                              smoothing=plan_smoothing(loaded), progress=update)
    report = {
        "plan": str(plan_file),
        "mission": loaded.mission.name,
        **certify_document(result),
        "settings": {"max_boxes": max_boxes, "tolerance": tolerance, "time_limit": time_limit,
                     "seed": seed},
    }
    rep.warn(mission_warnings(loaded.mission))
    classname = f"stlplan.certify.{loaded.mission.name}"
    rep.add(str(plan_file), outcome_cases(certify_outcomes(report), classname,
                                          plan_locations(loaded))
            + [constraint_case(o, classname)
               for o in certify_constraint_outcomes(loaded, report)],
            mission=loaded.mission.name, plan=str(plan_file), verdict=result.verdict)
    if output is not None:
        write_atomic(output, dumps(report))
    if as_json:
        print(dumps(report), end="")
    else:
        print("\n".join(certify_summary_lines(report)))
        if output is not None:
            from ..errors import printable

            print(f"  report written to {printable(str(output), lines=False)}",
                  file=sys.stderr)
    raise exit_with(result.verdict)
