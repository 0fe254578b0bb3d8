"""`stlplan plan MISSION`: find a plan robust to the worst chi the adversary can find."""

from __future__ import annotations

import sys
from enum import Enum
from pathlib import Path
from typing import Annotated

import typer

from .exits import FAILURE, OK, VIOLATED, fail, handle_errors


class Method(str, Enum):
    cg = "cg"
    dr = "dr"
    nominal = "nominal"


class Objective(str, Enum):
    mean = "mean"
    soft_worst = "soft-worst"


@handle_errors
def plan(
    mission_file: Annotated[Path, typer.Argument(metavar="MISSION", help="Mission YAML file.")],
    output: Annotated[Path | None, typer.Option("--output", "-o", help="Plan file to write "
                      "(default: MISSION-NAME.plan.json in the current folder).")] = None,
    method: Annotated[Method | None, typer.Option("--method", help="cg (counterexample-"
                      "guided, default), dr (domain randomisation) or nominal.")] = None,
    seed: Annotated[int | None, typer.Option("--seed", help="Random seed (default: the "
                    "mission's planner.seed, else 0).")] = None,
    initial_examples: Annotated[int | None, typer.Option(help="N0 for cg.")] = None,
    max_rounds: Annotated[int | None, typer.Option(help="M for cg.")] = None,
    smoothing: Annotated[float | None, typer.Option(help="k of the smooth robustness.")] = None,
    inner_iterations: Annotated[int | None, typer.Option(help="Optimiser steps per "
                                "round.")] = None,
    objective: Annotated[Objective | None, typer.Option(help="Loss over the examples.")] = None,
    dr_examples: Annotated[int | None, typer.Option(help="n for dr.")] = None,
    tolerance: Annotated[float | None, typer.Option(help="Repeat tolerance on chi.")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the plan summary as JSON.")]
    = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display.")] = False,
) -> None:
    """Plan for MISSION. Exit 0 if the worst case found satisfies the spec, 1 if not."""
    from ..mission.loader import load_mission
    from .jaxsetup import init_jax

    mission = load_mission(mission_file)
    init_jax(x64=True)
    from ..planning.planfile import plan_document, write_plan
    from ..planning.planner import plan as run_plan
    from ..planning.planner import settings_for
    from .progress import round_progress

    settings = settings_for(mission, {
        "method": method.value if method else None,
        "initial_examples": initial_examples,
        "max_rounds": max_rounds,
        "smoothing": smoothing,
        "inner_iterations": inner_iterations,
        "objective": objective.value if objective else None,
        "dr_examples": dr_examples,
        "tolerance": tolerance,
    })
    if seed is None:
        seed = int(mission.planner.get("seed", 0))
    target = output or Path(f"{mission.name}.plan.json")
    rounds = settings.max_rounds if settings.method == "cg" else 1
    try:
        with round_progress(rounds, quiet) as progress:
            result = run_plan(mission, settings, seed=seed, progress=progress)
    except KeyboardInterrupt:
        raise fail("interrupted: no plan was written", FAILURE) from None
    write_plan(result, target)
    doc = plan_document(result)
    if as_json:
        from ..io import dumps

        summary = {k: doc[k] for k in ("method", "seed", "status", "worst_case", "nominal",
                                       "timings")}
        summary["plan_file"] = str(target)
        summary["rounds"] = len(result.history)
        summary["examples"] = len(result.examples)
        print(dumps(summary), end="")
    else:
        w = result.worst
        print(f"{result.status}: worst exact robustness {w.rho:.6g} found by the adversary "
              f"({w.evaluated} chi evaluated); nominal {result.rho_nominal:.6g}")
        print(f"  method {settings.method}, seed {seed}, {len(result.history)} rounds, "
              f"{len(result.examples)} examples "
              f"({int(result.counterexample.sum())} counterexamples)")
        print(f"  time {result.total_seconds:.1f} s (compile {result.compile_seconds:.1f} s, "
              f"optimise {result.optimise_seconds:.1f} s)")
        print(f"  plan written to {target}")
    for note in result.notes:
        print(f"note: {note}", file=sys.stderr)
    if result.status == "failed":
        raise typer.Exit(FAILURE)
    raise typer.Exit(OK if result.succeeded else VIOLATED)
