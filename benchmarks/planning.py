"""Success rate and time of the planners on the paper's missions, judged independently.

Usage: python benchmarks/planning.py [--missions specs/satellite-mission-1.yaml,...]
           [--methods cg,dr,nominal] [--seeds 0-9] [--out benchmarks/results/planning.jsonl]

Every final plan is judged by the same falsifier (default budget, its own seed 1000 + seed),
never by the method's internal adversary; a trial succeeds when the exact robustness at the
judge's worst case is positive. Prints a Markdown table; one JSON line per trial goes to --out.
Plan times are in-process: compilation is paid per trial (persistent cache enabled, as in the
CLI), and reported separately.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time


def _seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out.extend(range(int(lo), int(hi or lo) + 1))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--missions",
                        default="specs/satellite-mission-1.yaml,specs/satellite-mission-2.yaml")
    parser.add_argument("--methods", default="cg,dr,nominal")
    parser.add_argument("--seeds", default="0-9")
    parser.add_argument("--out", default="")
    args = parser.parse_args()

    from stlcg_cli.cli.jaxsetup import init_jax

    init_jax(x64=True)
    import numpy as np

    from stlcg_cli.mission.loader import load_mission
    from stlcg_cli.planning.falsify import Falsifier, FalsifySettings
    from stlcg_cli.planning.planner import plan, settings_for
    from stlcg_cli.planning.problem import make_problem

    rows = []
    out = open(args.out, "a") if args.out else None  # noqa: SIM115
    for path in args.missions.split(","):
        mission = load_mission(path)
        judge_problem = make_problem(mission, 1000.0)
        judge = Falsifier(judge_problem, FalsifySettings())
        for method in args.methods.split(","):
            for seed in _seeds(args.seeds):
                settings = settings_for(mission, {"method": method})
                start = time.perf_counter()
                result = plan(mission, settings, seed=seed)
                wall = time.perf_counter() - start
                theta = {k: np.asarray(v) for k, v in result.theta.items()}
                verdict = judge(theta, np.random.default_rng(1000 + seed))
                row = {
                    "mission": mission.name, "method": method, "seed": seed,
                    "success": verdict.rho > 0, "judge_rho": verdict.rho,
                    "internal_rho": result.worst.rho, "rounds": len(result.history),
                    "examples": len(result.examples), "effort": result.effort_nominal,
                    "compile_s": result.compile_seconds, "optimise_s": result.optimise_seconds,
                    "wall_s": wall, "status": result.status,
                }
                rows.append(row)
                print(json.dumps(row), flush=True)
                if out:
                    out.write(json.dumps(row) + "\n")
                    out.flush()
    print()
    print("| mission | method | success | median wall (s) | median compile (s) | "
          "median optimise (s) | median judge rho | median examples |")
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    for key in dict.fromkeys((r["mission"], r["method"]) for r in rows):
        group = [r for r in rows if (r["mission"], r["method"]) == key]
        med = lambda f, g=group: statistics.median(r[f] for r in g)  # noqa: E731
        print(f"| {key[0]} | {key[1]} | {sum(r['success'] for r in group)}/{len(group)} | "
              f"{med('wall_s'):.1f} | {med('compile_s'):.1f} | {med('optimise_s'):.1f} | "
              f"{med('judge_rho'):.3f} | {med('examples'):.0f} |")


if __name__ == "__main__":
    main()
