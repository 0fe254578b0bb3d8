"""Where `stlplan plan` spends its time, phase by phase, in one process.

    python benchmarks/plan_profile.py specs/satellite-mission-1.yaml [--seed 0] [--cold]

Phases: imports (jax, the package), loading the mission, building the problem, lowering
(tracing) and XLA-compiling each program (the theta optimiser, the falsifier), the search
gate, then every optimiser and falsifier call of the cg rounds. ``--cold`` points the
persistent compilation cache at an empty folder. Prints a table; writes nothing.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

T0 = time.perf_counter()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mission")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--cold", action="store_true")
    opts = parser.parse_args()
    if opts.cold:
        os.environ["STLPLAN_CACHE_DIR"] = tempfile.mkdtemp()
    rows: list[tuple[str, float]] = []
    mark = [time.perf_counter()]

    def tick(name: str) -> None:
        now = time.perf_counter()
        rows.append((name, now - mark[0]))
        mark[0] = now

    import jax
    import jax.numpy as jnp

    from stlcg_cli.jaxsetup import init_jax

    init_jax(x64=True)
    jnp.zeros(1).block_until_ready()
    tick("import jax + first op")
    import numpy as np

    from stlcg_cli.mission.loader import load_mission
    from stlcg_cli.mission.simulate import initial_theta
    from stlcg_cli.planning import optimise_round, settings_for
    from stlcg_cli.problem import Falsifier, make_problem, make_theta_optimizer, sample_uniform
    from stlcg_cli.search import search_start
    tick("import stlcg_cli planning")
    mission = load_mission(opts.mission)
    tick("load mission")
    settings = settings_for(mission, {})
    problem = make_problem(mission, settings.smoothing,
                           constraint_weight=settings.constraint_weight)
    theta = initial_theta(mission, jnp.float64)
    rng = np.random.default_rng(opts.seed)
    cap = settings.initial_examples + settings.max_rounds
    buf = np.zeros((cap, problem.chi.size))
    first = sample_uniform(problem.chi, rng, settings.initial_examples)
    buf[: len(first)] = first
    count = len(first)
    tick("make problem")
    opt = make_theta_optimizer(problem, iterations=settings.inner_iterations,
                               learning_rate=settings.learning_rate,
                               objective=settings.objective, temperature=settings.temperature)
    mask = jnp.asarray(np.arange(cap) < count)
    ex = jnp.asarray(buf)
    lowered = opt.lower(theta, ex, mask, jnp.asarray(1.0))
    tick("optimizer: trace + lower")
    stepped = lowered.compile()
    tick("optimizer: XLA compile")

    def opt(th, examples, m):
        return stepped(th, examples, m, jnp.asarray(1.0))

    fal = Falsifier(problem, settings.falsify_settings())
    d = problem.chi.size
    lowered_f = fal._search.lower(theta, jnp.zeros((fal.settings.budget, d)), jnp.zeros((d,)))
    tick("falsifier: trace + lower")
    fal._search = lowered_f.compile()
    tick("falsifier: XLA compile")
    begin = search_start(problem, settings.search_settings(), theta, ex, mask, opt, opts.seed)
    tick(f"search gate ({begin.report.reason[:40]})")
    theta, result = begin.theta, begin.result
    for r in range(1, settings.max_rounds + 1):
        if r > 1 or result is None:
            mask = jnp.asarray(np.arange(cap) < count)
            result = optimise_round(stepped, theta, jnp.asarray(buf), mask)
            jax.block_until_ready(result)
            tick(f"round {r}: optimise ({count} examples)")
        theta = result.theta
        worst = fal(theta, rng, None)
        tick(f"round {r}: falsify (rho {worst.rho:+.4f})")
        if worst.robust:
            break
        buf[count] = worst.violating_chi()
        count += 1
    total = time.perf_counter() - T0
    print(f"{opts.mission}, seed {opts.seed}, cache {'cold' if opts.cold else 'warm'}, "
          f"{os.cpu_count()} cores, jax {jax.__version__}, {jax.devices()[0].platform}")
    print("| phase | seconds |\n|---|---:|")
    for name, sec in rows:
        print(f"| {name} | {sec:.2f} |")
    print(f"| total in process (interpreter start excluded) | {total:.2f} |")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
