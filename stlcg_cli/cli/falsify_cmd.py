"""`stlplan falsify PLAN`: search hard for exogenous parameters that break the plan."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .ci import GithubOption, JunitOption, Reporter, reporting
from .exits import exit_with, handle_errors


@handle_errors
def falsify(
    plan_file: Annotated[Path, typer.Argument(metavar="PLAN", help="Plan file (JSON).")],
    budget: Annotated[int, typer.Option(help="Sampled chi: box corners first, then a Latin "
                                        "hypercube.")] = 512,
    restarts: Annotated[int, typer.Option(help="Gradient-based local searches from the worst "
                                          "samples.")] = 16,
    iterations: Annotated[int, typer.Option(help="Steps of each local search.")] = 100,
    seed: Annotated[int, typer.Option("--seed", help="Random seed.")] = 0,
    output: Annotated[Path | None, typer.Option("--output", "-o", help="Write the report "
                      "(JSON).")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the report as JSON.")] = False,
    junit: JunitOption = None,
    github: GithubOption = False,
) -> None:
    """Find the chi that minimises the plan's exact robustness, and for each hard constraint
    the chi that minimises its margin. Exit 1 if the robustness is <= 0 or a margin < 0."""
    with reporting("falsify", junit, github, as_json=as_json, subject=str(plan_file),
                   outputs={"--output": output}) as rep:
        _falsify(rep, plan_file, budget, restarts, iterations, seed, output, as_json)


def _falsify(rep: Reporter, plan_file: Path, budget: int, restarts: int, iterations: int,
             seed: int, output: Path | None, as_json: bool) -> None:
    """The body of `falsify`, reporting its cases to ``rep``."""
    from ..judging import check_falsify_options

    check_falsify_options(budget, restarts, iterations, seed)
    if output is not None:
        from ..io import check_output

        check_output(output, "report", inputs=[plan_file], others={"--junit": rep.junit})
    from ..jaxsetup import init_jax

    init_jax(x64=True)
    from ..io import dumps, write_atomic
    from ..judging import (
        constraint_outcomes,
        falsify_document,
        falsify_plan,
        load_plan,
        plan_locations,
    )
    from ..mission.traps import mission_warnings
    from ..reports.outcomes import constraint_case, outcome_cases
    from ._common import constraint_lines

    loaded = load_plan(plan_file)
    found = falsify_plan(loaded, budget=budget, restarts=restarts, iterations=iterations,
                         seed=seed)
    report = falsify_document(found, str(plan_file))
    result = found.result
    rep.warn(mission_warnings(loaded.mission))
    classname = f"stlplan.falsify.{loaded.mission.name}"
    rep.add(str(plan_file), outcome_cases(list(found.worst), classname, plan_locations(loaded))
            + [constraint_case(o, classname)
               for o in constraint_outcomes(loaded, report["constraints"],
                                            how="the falsifier's worst case")],
            mission=loaded.mission.name, plan=str(plan_file), seed=seed)
    if output is not None:
        write_atomic(output, dumps(report))
    if as_json:
        print(dumps(report), end="")
    else:
        head = "no counterexample found" if result.robust else "COUNTEREXAMPLE found"
        print(f"{head}: worst exact robustness {result.rho:.6g} "
              f"({result.evaluated} chi evaluated in {result.seconds:.1f} s)")
        for name, value in report["formulas"].items():
            print(f"  {value:>12.6g}  {name}")
        for line in constraint_lines(report["constraints"]):
            print(line)
        shown = list(report["worst_chi"].items())
        if shown:
            print("  at " + ", ".join(f"{k}={v:.6g}" for k, v in shown[:12])
                  + (" ..." if len(shown) > 12 else ""))
        else:
            print("  (the mission has no exogenous parameters: one chi, evaluated once)")
    raise exit_with(found.verdict)
