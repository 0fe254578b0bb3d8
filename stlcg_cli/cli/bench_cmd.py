"""`stlplan bench MISSION...`: the paper's comparison, every plan judged by one falsifier."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from .exits import handle_errors


@handle_errors
def bench(
    missions: Annotated[list[Path] | None, typer.Argument(
        metavar="[MISSION]...", help="Mission files, or folders of them (e.g. "
        "specs/benchmarks, the planning suite).")] = None,
    family: Annotated[list[str] | None, typer.Option(
        "--family", help="A generated family of missions to bench (repeatable): "
        "multi-target, stepping-stones, narrow-passage, either-or, door-puzzle. Its "
        "instances are written to OUTPUT/missions/.")] = None,
    instances: Annotated[str, typer.Option(help="The family's instance seeds, e.g. 100-119 "
                         "(each draws a layout or a start; the planner seeds are --seeds).")]
    = "0-19",
    horizon: Annotated[int | None, typer.Option(help="The family's horizon in steps "
                       "(default: stlpy's example's).")] = None,
    size: Annotated[int | None, typer.Option(help="The family's size: target groups, stones "
                    "or key/door pairs (default: stlpy's example's).")] = None,
    methods: Annotated[str | None, typer.Option(help="Comma-separated: cg, cg2 (two "
                       "counterexamples per round), dr32, dr64, nominal, mip (default "
                       "cg,dr32,dr64,nominal; cg with --family).")]
    = None,
    seeds: Annotated[str | None, typer.Option(help="Planner seeds, e.g. 0-49 or 0,3,7-9 "
                     "(default 0-9; 0 with --family).")] = None,
    output: Annotated[Path, typer.Option("--output", "-o", help="Results folder (resumable: "
                      "trials already in it are skipped).")] = Path("bench-results"),
    workers: Annotated[int, typer.Option(help="Worker processes on this machine.")] = 1,
    scheduler: Annotated[str | None, typer.Option(help="Address of an existing Dask "
                         "distributed scheduler (tcp://HOST:PORT) to send trials to.")] = None,
    mip_time_limit: Annotated[list[float] | None, typer.Option(
        "--mip-time-limit", help="mip's solver time limit in seconds: once for every mission, "
        "or once per mission in order (default: each mission's planner.mip_time_limit, "
        "else 60).")] = None,
    certify: Annotated[bool, typer.Option("--certify", help="Also certify every plan over "
                       "the whole chi box (columns certified, certify_lower, ...).")] = False,
    certify_time_limit: Annotated[float, typer.Option(help="Time limit of each certification "
                                  "in seconds.")] = 60.0,
    restart: Annotated[bool, typer.Option("--restart", help="Discard the rows already in the "
                       "output folder instead of resuming.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display.")] = False,
) -> None:
    """Run every (mission, method, seed) trial and judge each plan with the same falsifier.

    Writes results.jsonl (a row per trial, appended as it ends), results.csv, summary.md and
    the plan files to the output folder. With --family, summary.md also holds a table per
    family: instances with a robust plan, proven infeasible, neither, and the times.
    """
    from ..bench.trials import Trial, parse_methods, parse_seeds, run_bench
    from ..errors import SpecError
    from ..io import check_output_folder
    from ..limits import check_count
    from ..mission.loader import load_mission

    check_output_folder(output, "bench results")
    if workers < 1:
        raise SpecError(f"--workers must be at least 1, got {workers}")
    check_count("workers", workers, option="--workers")
    method_list = parse_methods(methods or ("cg" if family else "cg,dr32,dr64,nominal"))
    seed_list = parse_seeds(seeds or ("0" if family else "0-9"))
    # a folder stands for the mission files in it (a suite such as specs/benchmarks)
    missions = [m for path in missions or []
                for m in (sorted(path.glob("*.y*ml")) if path.is_dir() else [path])]
    families: dict[str, str] = {}
    if family:
        from ..bench.families import check_parameters, instance_name, write_instances

        instance_list = parse_seeds(instances)
        for name in family:
            check_parameters(name, None, horizon, size)  # before anything is written
        for name in family:
            missions += write_instances(output / "missions", name, instance_list, horizon, size)
            label = instance_name(name, 0, horizon, size).rsplit("-s", 1)[0]
            families.update({instance_name(name, s, horizon, size): label
                             for s in instance_list})
    if not missions:
        raise SpecError("no mission files (*.yaml) in the given folders, and no --family")
    for path in missions:
        load_mission(path)  # validate every mission before any trial runs
    limits = list(mip_time_limit or [])
    if len(limits) not in (0, 1, len(missions)):
        raise SpecError(f"--mip-time-limit takes one value or one per mission ({len(missions)}),"
                        f" got {len(limits)}")
    if any(not limit > 0 for limit in limits):
        raise SpecError("--mip-time-limit must be positive")

    def options(index: int, method: str) -> tuple[tuple[str, object], ...]:
        if method != "mip" or not limits:
            return ()
        return (("mip_time_limit", float(limits[index if len(limits) > 1 else 0])),)

    if certify and not certify_time_limit > 0:
        raise SpecError("--certify-time-limit must be positive")
    limit = certify_time_limit if certify else None
    trials = [Trial(str(m), method, s, options(i, method), limit)
              for i, m in enumerate(missions) for method in method_list for s in seed_list]
    if quiet or not sys.stderr.isatty():
        run_bench(trials, output, workers=workers, scheduler=scheduler, restart=restart)
    else:
        from rich.console import Console
        from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

        successes = [0]
        with Progress(
            TextColumn("[bold]bench[/bold] {task.description}"),
            BarColumn(),
            TextColumn("{task.completed}/{task.total} trials"),
            TimeRemainingColumn(),
            console=Console(stderr=True),
        ) as bar:
            task = bar.add_task("starting", total=None)

            def on_row(row: dict[str, Any], index: int, total: int) -> None:
                successes[0] += bool(row["success"])
                bar.update(task, total=total, completed=index,
                           description=f"{successes[0]} successes; last: {row['mission']} "
                           f"{row['method']} seed {row['seed']}")

            run_bench(trials, output, workers=workers, scheduler=scheduler, on_row=on_row,
                      restart=restart)
    if families:
        from ..bench.families import family_summary
        from ..bench.trials import read_rows
        from ..io import write_atomic

        table = family_summary(read_rows(output / "results.jsonl"), families)
        summary_path = output / "summary.md"
        write_atomic(summary_path, summary_path.read_text(encoding="utf-8") + "\n" + table)
    print((output / "summary.md").read_text(), end="")
