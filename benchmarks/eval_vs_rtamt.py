"""Whole-process `stlplan eval` against rtamt's offline discrete-time monitor on one CSV trace.

Usage: python benchmarks/eval_vs_rtamt.py [--n 100000] [--dt 0.1] [--repeat 3] [--no-cache]
                                          [--baseline PATH]

Writes a CSV of N samples (t, x, y), then for each formula times fresh processes: `python -m
stlcg_cli.cli.app eval SPEC --trace FILE --json` (exact semantics, NumPy) and a small script
that reads the same CSV and evaluates the same formula with rtamt 0.4.10
(`StlDiscreteTimeSpecification`, Python back end). Each run is a new process, so start-up,
imports, parsing and reading the CSV are all counted. Prints a Markdown table: median wall
time and the child's CPU time (user + system) per run, the ratio rtamt / stlplan, and both
robustness values at t = 0, which must agree.

Conventions. rtamt's until is strict in its left operand at the witness (phi must hold on
[t, t'), ours on [t, t']), so `phi U[a, b] psi` is given to rtamt as
`phi until[a:b] (psi and phi)`, which is equal at every sample where the window lies in the
trace. Past the end of the trace rtamt pads F with -inf and G with +inf where our windows are
clamped to the last sample; the two agree wherever a window holds at least one sample, hence
at t = 0 for all formulas here (the value compared).

The package is byte-compiled first (`compileall`), as an installed package is (rtamt's is).
`--no-cache` sets STLPLAN_NO_CACHE=1, so the stlplan process also rebuilds the parser tables
that it otherwise loads from ~/.cache/stlplan/grammar. `--baseline PATH` adds a column timing
the same eval command run from another checkout of the project (e.g. one from before the
NumPy evaluator, whose exact eval went through JAX).
"""

from __future__ import annotations

import argparse
import compileall
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]

#: (stlplan spec, rtamt spec with the same value at t = 0; intervals in seconds)
FORMULAS = [
    ("G (x > -5 -> F[0, 5] y < 0.5)", "always((x > -5) implies (eventually[0:5](y < 0.5)))"),
    ("G[0, 5] (F[0, 2] x > 0.5)", "always[0:5](eventually[0:2](x > 0.5))"),
    ("(x >= -1) U[0, 5] (y <= 0)", "(x >= -1) until[0:5] ((y <= 0) and (x >= -1))"),
]

RTAMT_SCRIPT = """
import sys
import numpy as np
import rtamt

path, text, dt = sys.argv[1], sys.argv[2], float(sys.argv[3])
table = np.loadtxt(path, delimiter=",", skiprows=1)
spec = rtamt.StlDiscreteTimeSpecification()
spec.declare_var("x", "float")
spec.declare_var("y", "float")
spec.declare_var("out", "float")
spec.set_sampling_period(round(dt * 1000), "ms", 0.1)
spec.spec = "out = " + text
spec.parse()
rho = spec.evaluate({"time": table[:, 0].tolist(), "x": table[:, 1].tolist(),
                     "y": table[:, 2].tolist()})
print(repr(float(rho[0][1])))
"""


def write_trace(path: Path, n: int, dt: float, seed: int = 0) -> None:
    """A smooth-plus-noise trace with columns t, x, y."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    x = 1.5 * np.sin(0.37 * t) + 0.3 * rng.normal(size=n)
    y = np.cos(0.11 * t) + 0.3 * rng.normal(size=n)
    np.savetxt(path, np.stack([t, x, y], axis=1), delimiter=",", header="t,x,y",
               comments="", fmt="%.6f")


def run(cmd: list[str], env: dict[str, str]) -> tuple[float, float, str]:
    """(wall seconds, child CPU seconds, stdout) of one fresh process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run(
        cmd, capture_output=True, text=True, env=env, check=False, cwd=tempfile.gettempdir()
    )
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode not in (0, 1):
        raise RuntimeError(f"{cmd[:4]} failed ({proc.returncode}): {proc.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, proc.stdout


def timed(cmd: list[str], env: dict[str, str], repeat: int) -> tuple[float, float, str]:
    """Median wall and CPU time over ``repeat`` fresh processes (one run if it takes > 20 s)."""
    walls, cpus, out = [], [], ""
    for _ in range(repeat):
        wall, cpu, out = run(cmd, env)
        walls.append(wall)
        cpus.append(cpu)
        if wall > 20:
            break
    return statistics.median(walls), statistics.median(cpus), out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100_000)
    parser.add_argument("--dt", type=float, default=0.1)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--no-cache", action="store_true")
    parser.add_argument("--baseline", type=Path, default=None)
    args = parser.parse_args()

    import rtamt  # noqa: F401  (fail early if it is missing: pip install -e ".[dev]")

    env = {k: v for k, v in os.environ.items() if k != "STLPLAN_DEBUG"}
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    if args.no_cache:
        env["STLPLAN_NO_CACHE"] = "1"
    compileall.compile_dir(REPO / "stlcg_cli", quiet=1)
    base_env = None
    if args.baseline is not None:
        compileall.compile_dir(args.baseline / "stlcg_cli", quiet=1)
        base_env = {**env, "PYTHONPATH": str(args.baseline.resolve())}
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        trace = Path(tmp) / "trace.csv"
        write_trace(trace, args.n, args.dt)
        for ours, theirs in FORMULAS:
            cmd = [sys.executable, "-m", "stlcg_cli.cli.app", "eval", ours, "--trace",
                   str(trace), "--json"]
            s_wall, s_cpu, out = timed(cmd, env, args.repeat)
            data = json.loads(out)
            rho_s = data["robustness"]
            cmd = [sys.executable, "-c", RTAMT_SCRIPT, str(trace), theirs, str(args.dt)]
            r_wall, r_cpu, out = timed(cmd, env, args.repeat)
            rho_r = float(out)
            agree = abs(rho_s - rho_r) <= 1e-9 * max(1.0, abs(rho_r))
            base = None
            if base_env is not None:
                cmd = [sys.executable, "-c", "from stlcg_cli.cli.app import main; main()",
                       "eval", ours, "--trace", str(trace), "--json"]
                b_wall, b_cpu, out = timed(cmd, base_env, args.repeat)
                rho_b = json.loads(out)["robustness"]
                agree = agree and abs(rho_s - rho_b) <= 1e-9 * max(1.0, abs(rho_b))
                base = (b_wall, b_cpu)
            rows.append((ours, s_wall, s_cpu, r_wall, r_cpu, rho_s, rho_r, agree, base))

    load = ", ".join(f"{v:.1f}" for v in os.getloadavg())
    print(f"N = {args.n}, dt = {args.dt} s, median of {args.repeat} fresh processes "
          f"(rtamt runs over 20 s once); Python {platform.python_version()}, "
          f"{platform.machine()}, {os.cpu_count()} CPUs, load average {load}")
    print()
    extra = " baseline wall (s) | baseline CPU (s) |" if base_env is not None else ""
    print("| formula | stlplan wall (s) | rtamt wall (s) | ratio | stlplan CPU (s) "
          f"| rtamt CPU (s) | ratio |{extra} rho stlplan | rho rtamt | agree |")
    print("|---|---:|---:|---:|---:|---:|---:|" + ("---:|---:|" if extra else "")
          + "---:|---:|:---:|")
    for f, s_wall, s_cpu, r_wall, r_cpu, rho_s, rho_r, agree, base in rows:
        cells = f" {base[0]:.2f} | {base[1]:.2f} |" if base is not None else ""
        print(f"| `{f}` | {s_wall:.2f} | {r_wall:.2f} | {r_wall / s_wall:.1f} | {s_cpu:.2f} "
              f"| {r_cpu:.2f} | {r_cpu / s_cpu:.1f} |{cells} {rho_s:.6g} | {rho_r:.6g} "
              f"| {'yes' if agree else 'NO'} |")
    if not all(r[7] for r in rows):
        sys.exit(1)


if __name__ == "__main__":
    main()
