"""`stlplan plan MISSION`: find a plan robust to the worst chi the adversary can find."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from ..choices import Method, Objective
from ..choices import SearchMode as Search
from ..errors import printable
from ._common import constraint_lines
from .exits import INTERRUPTED, TERMINATED, Terminated, exit_with, fail, handle_errors

if TYPE_CHECKING:
    from ..errors import SettingError, SpecError

#: The option of each planner setting (a ``PlannerSettings`` field) that `plan` sets.
OPTIONS = {
    "method": "--method", "initial_examples": "--initial-examples",
    "max_rounds": "--max-rounds", "smoothing": "--smoothing",
    "inner_iterations": "--inner-iterations", "objective": "--objective",
    "dr_examples": "--dr-examples", "tolerance": "--tolerance",
    "mip_time_limit": "--time-limit", "mip_facets": "--facets", "search": "--search",
    "starts": "--starts", "continuation": "--continuation", "mip_seed": "--mip-seed",
    "bound_time_limit": "--bound-time-limit",
}


@handle_errors
def plan(
    mission_file: Annotated[Path, typer.Argument(metavar="MISSION", help="Mission YAML file.")],
    output: Annotated[Path | None, typer.Option("--output", "-o", help="Plan file to write "
                      "(default: MISSION-NAME.plan.json in the current folder).")] = None,
    method: Annotated[Method | None, typer.Option("--method", help="cg (counterexample-"
                      "guided, default), dr (domain randomisation), nominal, or mip (mixed-integer "
                      "program, needs the [mip] extra).")] = None,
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
    time_limit: Annotated[float | None, typer.Option("--time-limit", help="mip: solver time "
                          "limit in seconds (default: planner.mip_time_limit, else 60).")] = None,
    facets: Annotated[int | None, typer.Option("--facets", help="mip: sides of the polygons "
                      "that replace norms, per plane (default 16).")] = None,
    gain_from: Annotated[Path | None, typer.Option("--gain-from", help="mip: take the fixed "
                         "gain K from this plan file (default: the mission's initial K).")]
    = None,
    chi_file: Annotated[Path | None, typer.Option("--chi-file", help="mip: JSON list of chi "
                        "objects to plan for (default: the nominal chi).")] = None,
    search: Annotated[Search | None, typer.Option("--search", help="Global search for the "
                      "starting design: auto (default: only if the local optimum for the "
                      "nominal chi violates the spec), always, off.")] = None,
    starts: Annotated[int | None, typer.Option("--starts", help="Designs optimised together "
                      "by the global search (default 16).")] = None,
    continuation: Annotated[bool | None, typer.Option("--continuation/--no-continuation",
                            help="Raise the smoothing k in stages (k/100, k/10, k) in the "
                            "global search (default on).")] = None,
    mip_seed: Annotated[bool | None, typer.Option("--mip-seed/--no-mip-seed", help="Add the "
                        "nominal mixed-integer optimum as a start (default: automatic, for "
                        "linear models with HiGHS installed when no other start satisfies the "
                        "examples).")] = None,
    bound_time_limit: Annotated[float | None, typer.Option(
        "--bound-time-limit", help="Seconds for the MILP that bounds the robustness any "
        "design reaches, which proves that no plan exists when the bound is below zero "
        "(linear models, open-loop designs; default 30).")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the plan summary as JSON.")]
    = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display.")] = False,
) -> None:
    """Plan for MISSION. Exit 0 if the worst case found satisfies the spec, 1 if not (or if
    no plan can exist: status infeasible, with the bound that proves it)."""
    from ..io import check_output, safe_file_name
    from ..jaxsetup import init_jax
    from ..limits import check_seed
    from ..mission.loader import load_mission

    mission = load_mission(mission_file)
    if seed is not None:
        check_seed(seed)
    target = check_output(output or Path(safe_file_name(mission.name, ".plan.json")),
                          "plan file",
                          inputs=[p for p in (mission_file, gain_from, chi_file) if p])
    init_jax(x64=True)
    from ..errors import SettingError
    from ..judging import plan_document, write_plan
    from ..usecases import PlanRequest, plan_mission, rounds_of
    from ._common import round_progress

    request = PlanRequest(overrides={  # each a PlannerSettings field; None: not given
        "method": method, "initial_examples": initial_examples, "max_rounds": max_rounds,
        "smoothing": smoothing, "inner_iterations": inner_iterations, "objective": objective,
        "dr_examples": dr_examples, "tolerance": tolerance, "mip_time_limit": time_limit,
        "mip_facets": facets, "search": search, "starts": starts,
        "continuation": continuation,
        "mip_seed": None if mip_seed is None else ("on" if mip_seed else "off"),
        "bound_time_limit": bound_time_limit,
    }, seed=seed, gain_from=gain_from, chi_file=chi_file)
    try:
        with round_progress(rounds_of(mission, request), quiet) as progress:
            result = plan_mission(mission, request, progress)
    except SettingError as err:
        raise named(err) from None
    except KeyboardInterrupt:
        raise fail("interrupted: no plan was written", INTERRUPTED) from None
    except Terminated:
        raise fail("terminated: no plan was written", TERMINATED) from None
    write_plan(result, target)
    doc = plan_document(result)
    if as_json:
        from ..io import dumps

        summary = {k: doc[k] for k in ("method", "seed", "status", "worst_case", "nominal",
                                       "constraints", "cost", "timings")}
        if "mip" in doc:
            summary["mip"] = doc["mip"]
        if "search" in doc:
            summary["search"] = doc["search"]
        if "upper_bound" in doc:
            summary["upper_bound"] = doc["upper_bound"]
        summary["plan_file"] = str(target)
        summary["rounds"] = len(result.history)
        summary["examples"] = len(result.examples)
        print(dumps(summary), end="")
    else:
        w = result.worst
        bound = result.bound
        if bound is not None and bound.proves_infeasible:
            blocking = bound.blocking or "no design reaches a positive robustness"
            print(f"{result.status}: no plan exists: {blocking}")
            print(f"  upper bound {bound.value:.6g} at {bound.where} ({bound.method}: "
                  f"{bound.detail}); the design at hand scores {w.rho:.6g}")
        else:
            print(f"{result.status}: worst exact robustness {w.rho:.6g} found by the adversary "
                  f"({w.evaluated} chi evaluated); nominal {result.rho_nominal:.6g}")
        for line in constraint_lines(doc["constraints"]):
            print(line)
        print(f"  method {result.settings.method}, seed {result.seed}, "
              f"{len(result.history)} rounds, {len(result.examples)} examples "
              f"({int(result.counterexample.sum())} counterexamples)")
        print(f"  time {result.total_seconds:.1f} s (compile {result.compile_seconds:.1f} s, "
              f"optimise {result.optimise_seconds:.1f} s)")
        if result.mip is not None:
            r = result.mip
            print(f"  mip: {r.status}, gap {r.gap:.3g}, solver {r.solver_seconds:.1f} s "
                  f"(limit {r.time_limit:g} s); {r.continuous} continuous + {r.binary} binary "
                  f"variables, {r.constraints} constraints; robustness claimed "
                  f"{r.claimed_rho:.6g}, re-simulated {min(r.resimulated_rho):.6g}")
        if result.search is not None:
            print(f"  {result.search.summary()}")
        print(f"  plan written to {printable(str(target), lines=False)}")
    notes = result.notes if result.mip is None else result.notes[1:]
    for note in notes:
        print(f"note: {printable(note)}", file=sys.stderr)
    raise exit_with(result.status)


def named(err: SettingError) -> SpecError:
    """The error, naming where the setting came from: its option, else the mission."""
    from ..errors import SpecError

    where = OPTIONS.get(err.setting, "the mission's planner block")
    label = f"planner setting {err.setting}"
    return SpecError(err.message.replace(label, f"{label} ({where})", 1))
