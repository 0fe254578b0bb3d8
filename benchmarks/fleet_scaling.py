"""Compile and plan time of a fleet as it grows: N = 1, 2, 4, 8, 16, 32 agents.

    python benchmarks/fleet_scaling.py -o benchmarks/results/fleet-scaling \
        [--sizes 1,2,4,8,16,32] [--seed 100] [--timeout 900] [--fixed-work]

Each size is one instance of the ``fleet-goals`` family (N double integrators, each to its own
goal disc, every pair 0.5 m apart; stlcg_cli.bench.families), planned twice by a fresh
``stlplan plan`` process with the default settings: *cold* with an empty compilation cache
(its own folder), then *warm* on the cache the cold run left. Each run's whole-process wall
time, the planner's own compile and optimisation times, its status and worst-case robustness
are written to ``FOLDER/results.json`` and as a table to ``FOLDER/summary.md``, with the
machine's load average at the start and end of each run, and per-agent and per-pair costs
(the spec has N (N - 1) / 2 separation formulas, so a cost that grows like N^2 is linear in
the spec's size).

``--fixed-work`` plans every size with the same work instead of the defaults (one round of
100 optimiser steps, no global search, no MILP seed or bound): what one step costs as the
fleet grows, apart from how many rounds a harder instance needs.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from stlcg_cli.bench.families import generate

STLPLAN = [sys.executable, "-c", "from stlcg_cli.cli.app import main; main()"]


def _load() -> str:
    return " ".join(Path("/proc/loadavg").read_text().split()[:3])


FIXED_WORK = ["--max-rounds", "1", "--inner-iterations", "100", "--search", "off",
              "--no-mip-seed", "--bound-time-limit", "0.001"]


def _run(mission: Path, plan: Path, cache: Path, timeout: float,
         options: list[str]) -> dict[str, object]:
    env = dict(os.environ, STLPLAN_CACHE_DIR=str(cache))
    load = _load()
    start = time.perf_counter()
    try:
        proc = subprocess.run([*STLPLAN, "plan", str(mission), "-o", str(plan), "--json", "-q",
                               *options],
                              capture_output=True, text=True, env=env, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"exit": None, "wall_s": timeout, "status": "timeout", "load": [load, _load()]}
    wall = time.perf_counter() - start
    row: dict[str, object] = {"exit": proc.returncode, "wall_s": round(wall, 2),
                              "load": [load, _load()]}
    try:
        doc = json.loads(proc.stdout)
    except json.JSONDecodeError:
        row["status"] = "no-report"
        row["stderr"] = proc.stderr[-2000:]
        return row
    row["status"] = doc.get("status")
    row["worst_case"] = (doc.get("worst_case") or {}).get("rho_exact")
    timings = doc.get("timings") or {}
    row["compile_s"] = timings.get("compile_s")
    row["optimise_s"] = timings.get("optimise_s")
    row["rounds"] = len(doc["rounds"]) if isinstance(doc.get("rounds"), list) else doc.get("rounds")
    return row


def _summary(rows: list[dict[str, object]], options: list[str]) -> str:
    lines = [
        f"Machine: {platform.node()} ({os.cpu_count()} CPUs), Python {platform.python_version()}.",
        "Each size planned by a fresh process: cold (empty compilation cache), then warm; "
        f"options: {' '.join(options) or 'the defaults'}.",
        "",
        "| N | pairs | run | status | worst rho | wall s | compile s | optimise s | wall s / N "
        "| wall s / pair | load (start, end) |",
        "|---:|---:|---|---|---:|---:|---:|---:|---:|---:|---|",
    ]
    for row in rows:
        n = int(row["agents"])  # type: ignore[call-overload]
        pairs = n * (n - 1) // 2
        wall = float(row["wall_s"])  # type: ignore[arg-type]
        rho = row.get("worst_case")
        fmt = lambda v: "" if v is None else f"{float(v):.1f}"  # noqa: E731
        lines.append(
            f"| {n} | {pairs} | {row['run']} | {row['status']} | "
            f"{'' if rho is None else f'{float(rho):.3f}'} | {wall:.1f} | "
            f"{fmt(row.get('compile_s'))} | {fmt(row.get('optimise_s'))} | {wall / n:.2f} | "
            f"{'' if not pairs else f'{wall / pairs:.2f}'} | {', '.join(row['load'])} |"  # type: ignore[arg-type]
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", type=Path, required=True)
    parser.add_argument("--sizes", default="1,2,4,8,16,32")
    parser.add_argument("--seed", type=int, default=100)
    parser.add_argument("--timeout", type=float, default=900.0)
    parser.add_argument("--fixed-work", action="store_true")
    args = parser.parse_args(argv)
    options = FIXED_WORK if args.fixed_work else []
    out: Path = args.output
    (out / "missions").mkdir(parents=True, exist_ok=True)
    (out / "plans").mkdir(exist_ok=True)
    rows: list[dict[str, object]] = []
    for n in (int(s) for s in args.sizes.split(",")):
        mission = out / "missions" / f"fleet-goals-n{n}-s{args.seed}.yaml"
        mission.write_text(generate("fleet-goals", args.seed, None, n), encoding="utf-8")
        with tempfile.TemporaryDirectory(prefix="stlplan-cache-") as cache:
            for run in ("cold", "warm"):
                plan = out / "plans" / f"{mission.stem}-{run}.json"
                row = {"agents": n, "run": run,
                       **_run(mission, plan, Path(cache), args.timeout, options)}
                rows.append(row)
                print(json.dumps(row), file=sys.stderr, flush=True)
        (out / "results.json").write_text(json.dumps(rows, indent=1) + "\n", encoding="utf-8")
        (out / "summary.md").write_text(_summary(rows, options), encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
