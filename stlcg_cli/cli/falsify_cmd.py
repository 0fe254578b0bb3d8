"""`stlplan falsify PLAN`: search hard for exogenous parameters that break the plan."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .ci import GithubOption, JunitOption, Reporter, reporting
from .exits import OK, VIOLATED, handle_errors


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
    with reporting("falsify", junit, github, as_json=as_json, subject=str(plan_file)) as rep:
        _falsify(rep, plan_file, budget, restarts, iterations, seed, output, as_json)


def _falsify(rep: Reporter, plan_file: Path, budget: int, restarts: int, iterations: int,
             seed: int, output: Path | None, as_json: bool) -> None:
    """The body of `falsify`, reporting its cases to ``rep``."""
    from ..errors import SpecError
    from ..limits import check_count

    for name, value in (("budget", budget), ("restarts", restarts), ("iterations", iterations)):
        if value < 1:
            raise SpecError(f"--{name} must be at least 1, got {value}")
        check_count(name, value, option=f"--{name}")
    if seed < 0:
        raise SpecError(f"--seed must be a non-negative integer, got {seed}")
    if output is not None:
        from ..io import check_output

        check_output(output, "report", inputs=[plan_file])
    from .jaxsetup import init_jax

    init_jax(x64=True)
    import numpy as np

    from ..planning.falsify import Falsifier, FalsifySettings
    from ..planning.planfile import constraints_document, load_plan
    from ..planning.problem import make_problem
    from .verify_cmd import theta_arrays

    loaded = load_plan(plan_file)
    smoothing = float(loaded.document.get("settings", {}).get("smoothing", 1000.0))
    problem = make_problem(loaded.mission, smoothing)
    settings = FalsifySettings(budget=budget, restarts=restarts, iterations=iterations)
    theta = theta_arrays(loaded.theta)
    result = Falsifier(problem, settings)(theta, np.random.default_rng(seed))
    from ..mission.nan import check_robustness

    check_robustness(loaded.mission, theta, result.chi, result.rho, "the worst-case robustness")
    report = {
        "plan": str(plan_file),
        "mission": loaded.mission.name,
        "worst_chi": dict(zip(problem.chi.names, result.chi.tolist())),
        "rho_exact": result.rho,
        "rho_smooth": result.rho_smooth,
        "satisfied": result.robust,  # the spec and every hard constraint
        "spec_satisfied": result.rho > 0,
        "formulas": dict(zip(loaded.mission.formulas, result.formulas.tolist())),
        "constraints": constraints_document(loaded.mission, result),
        "constraints_satisfied": result.constraints_hold,
        "evaluated": result.evaluated,
        "seconds": result.seconds,
        "settings": {"budget": budget, "restarts": restarts, "iterations": iterations,
                     "seed": seed},
    }
    from ..mission.traps import mission_warnings
    from ..planning.outcomes import (
        outcomes_document,
        plan_locations,
        verdict,
        verdicts,
        worst_outcomes,
    )
    from ..reports.outcomes import outcome_cases

    report["verdicts"] = {"rho_exact": verdict(result.rho),
                          "rho_smooth": verdict(result.rho_smooth),
                          "formulas": verdicts(report["formulas"])}
    how = (f"the falsifier's worst chi ({result.evaluated} chi evaluated: box corners, a Latin "
           f"hypercube and {restarts} local searches, seed {seed}); formulas at that chi")
    outcomes = worst_outcomes(loaded, theta, problem.chi.names, result.chi[None],
                              np.asarray([result.rho]), np.asarray(result.formulas)[None],
                              how=how)
    report["worst"] = outcomes_document(outcomes)
    rep.warn(mission_warnings(loaded.mission))
    rep.add(str(plan_file), outcome_cases(outcomes, f"stlplan.falsify.{loaded.mission.name}",
                                          plan_locations(loaded)),
            mission=loaded.mission.name, plan=str(plan_file), seed=seed)
    from ..io import dumps, write_atomic

    if output is not None:
        write_atomic(output, dumps(report))
    if as_json:
        print(dumps(report), end="")
    else:
        from .plan_cmd import constraint_lines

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
    raise typer.Exit(OK if result.robust else VIOLATED)
