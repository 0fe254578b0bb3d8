"""Time exact robustness and the smooth gradient against the trace length N.

Usage: python benchmarks/robustness.py [--sizes 1e3,1e4,1e5,1e6] [--repeat 7] [--dt 0.1]

Prints a Markdown table: median wall time per call after compilation (float32, CPU), and
the ratio to the previous size. Linear cost means time(10 N) / time(N) close to 10.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import jax
import jax.numpy as jnp
import numpy as np

import stlcg_cli as stl

SPEC = "((x >= 0) U (y <= 0)) and G[0, 5] (F[0, 2] (x > 0.5))"


def _median_time(fn, arg, repeat: int) -> float:
    jax.block_until_ready(fn(arg))  # compile and warm up
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        jax.block_until_ready(fn(arg))
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="1e3,1e4,1e5,1e6")
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--dt", type=float, default=0.1)
    parser.add_argument("--smoothing", type=float, default=100.0)
    args = parser.parse_args()
    sizes = [int(float(s)) for s in args.sizes.split(",")]
    phi = stl.parse_formula(SPEC)
    exact = jax.jit(stl.compile_formula(phi, ["x", "y"], args.dt))
    smooth = stl.compile_formula(phi, ["x", "y"], args.dt, smoothing=args.smoothing)
    grad = jax.jit(jax.grad(smooth))
    rng = np.random.default_rng(0)
    print(f"spec: `{SPEC}`, dt = {args.dt}, k = {args.smoothing:g}, float32, "
          f"{platform.processor() or platform.machine()}, jax {jax.__version__}, "
          f"{jax.devices()[0].platform}")
    print()
    print("| N | exact robustness (ms) | ratio | smooth gradient (ms) | ratio |")
    print("|---:|---:|---:|---:|---:|")
    previous = None
    for n in sizes:
        X = jnp.asarray(rng.uniform(-1, 1, size=(n, 2)), jnp.float32)
        t_exact = _median_time(exact, X, args.repeat)
        t_grad = _median_time(grad, X, args.repeat)
        ratios = ("", "") if previous is None else (
            f"{t_exact / previous[0]:.1f}", f"{t_grad / previous[1]:.1f}")
        print(f"| {n:.0e} | {1e3 * t_exact:.2f} | {ratios[0]} | {1e3 * t_grad:.2f} | {ratios[1]} |")
        previous = (t_exact, t_grad)


if __name__ == "__main__":
    main()
