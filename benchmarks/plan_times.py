"""Whole-process `stlplan plan` times on mission files, with a baseline from the same run.

    python benchmarks/plan_times.py specs/benchmarks/*.yaml --seeds 0-2 [--cold]

Each (mission, seed) is planned in a fresh process (imports, tracing, compilation, the
planner, the judge inside `plan`, writing the plan); the wall time and the exit code are
recorded. The baseline is `stlplan check` of the same mission in a fresh process (start-up
and loading only), measured in the same run, so a ratio survives machines of different
speed. ``--cold`` points the persistent compilation cache at an empty folder for every run;
without it the cache is warm after each mission's first seed. Prints a markdown table of
the median per mission and writes nothing else.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def run(args: list[str], env: dict[str, str]) -> tuple[float, int]:
    start = time.perf_counter()
    proc = subprocess.run(args, env=env, capture_output=True, text=True)
    return time.perf_counter() - start, proc.returncode


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("missions", nargs="+", type=Path)
    parser.add_argument("--seeds", default="0-2")
    parser.add_argument("--cold", action="store_true")
    opts = parser.parse_args()
    lo, _, hi = opts.seeds.partition("-")
    seeds = range(int(lo), int(hi or lo) + 1)
    cli = [sys.executable, "-c", "from stlcg_cli.cli.app import main; main()"]
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}; cache {'cold (empty per run)' if opts.cold else 'warm'}")
    print("| mission | exit codes | median plan (s) | min / max (s) | check baseline (s) "
          "| ratio |")
    print("|---|---|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as work:
        for mission in opts.missions:
            walls, codes = [], []
            for seed in seeds:
                env = dict(os.environ)
                if opts.cold:
                    env["STLPLAN_CACHE_DIR"] = tempfile.mkdtemp(dir=work)
                out = Path(work) / f"{mission.stem}-{seed}.plan.json"
                wall, code = run([*cli, "plan", str(mission), "--seed", str(seed), "-o",
                                  str(out), "--quiet"], env)
                walls.append(wall)
                codes.append(code)
            base, _ = run([*cli, "check", str(mission)], dict(os.environ))
            median = statistics.median(walls)
            print(f"| {mission.stem} | {','.join(map(str, codes))} | {median:.1f} | "
                  f"{min(walls):.1f} / {max(walls):.1f} | {base:.2f} | {median / base:.0f} |",
                  flush=True)


if __name__ == "__main__":
    main()
