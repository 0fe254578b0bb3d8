"""Plan generated families of missions with the default settings, and label every instance.

    python benchmarks/families.py -o benchmarks/results/families-held-out \
        --instances 100-119 [--family narrow-passage ...] [--horizon T]

For each family (default: all five, each at stlpy's example horizon and size):

1. **default**: ``stlplan bench --family F --instances ... --certify`` (cg, planner seed 0,
   every default setting; the bench's judge and a certification of each plan);
2. **reference**, for the instances the default run left unresolved (neither a robust and
   certified plan nor a proof that none exists): the same with generous budgets (MIP seed
   120 s per MILP, bound 300 s, 20 rounds), to tell a weak default from an open instance.

Each instance is labelled by what was shown, in either run: *feasible* (a robust plan,
certified over the whole start box), *infeasible* (an upper bound below zero) or *unknown*.
The table reports, per family, the labels and the default run's success on the feasible
instances with its median and worst whole-trial time (plan wall time; the judge and the
certification not included), and how fast the default run reported the infeasible ones.

Instances 0-19 of every family are reserved for training: the defaults of the global step
and of the bound were chosen looking at narrow passage and stepping stones 0-11 and at
stlpy's own instances at horizons 50-100; 100-119 are held out and were not looked at.
Writes ``FOLDER/<family>/default`` and ``FOLDER/<family>/reference`` (stlplan bench
folders) and ``FOLDER/summary.md``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path
from typing import Any

from stlcg_cli.bench.families import FAMILIES, instance_name, label, write_instances
from stlcg_cli.bench.trials import Trial, parse_seeds, run_bench

#: The reference run's budgets (planner overrides).
REFERENCE = (("mip_seed_time_limit", 120.0), ("bound_time_limit", 300.0), ("max_rounds", 20))


def resolved(row: dict[str, Any]) -> bool:
    return bool(row.get("success") and row.get("certified") == "certified") or (
        row.get("status") == "infeasible")


def run_family(folder: Path, family: str, instances: list[int], horizon: int | None,
               certify_limit: float) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    missions = write_instances(folder / "missions", family, instances, horizon)
    trials = [Trial(str(m), "cg", 0, (), certify_limit) for m in missions]
    default = run_bench(trials, folder / "default")
    open_ = {r["mission"] for r in default if not resolved(r)}
    names = {str(m): instance_name(family, s, horizon) for m, s in zip(missions, instances)}
    again = [Trial(str(m), "cg", 0, REFERENCE, certify_limit) for m in missions
             if names[str(m)] in open_]
    reference = run_bench(again, folder / "reference") if again else []
    return default, reference


def table_row(family: str, default: list[dict[str, Any]],
              reference: list[dict[str, Any]]) -> str:
    by_mission: dict[str, list[dict[str, Any]]] = {}
    for row in [*default, *reference]:
        by_mission.setdefault(str(row["mission"]), []).append(row)
    labels = {m: label(rows) for m, rows in by_mission.items()}
    feasible = [m for m, v in labels.items() if v == "feasible"]
    won = [r for r in default if r["mission"] in feasible and resolved(r)]
    walls = [float(r["wall_s"]) for r in default]
    proofs = [float(r["wall_s"]) for r in default if r.get("status") == "infeasible"]
    infeasible = [m for m, v in labels.items() if v == "infeasible"]
    fast = sum(w <= 60.0 for w in proofs)
    return (f"| {family} | {len(labels)} | {len(feasible)} | {len(infeasible)} "
            f"| {list(labels.values()).count('unknown')} | {len(won)}/{len(feasible)} "
            f"| {statistics.median(walls):.1f} | {max(walls):.1f} "
            f"| {len(proofs)}/{len(infeasible)}, {fast} within 60 s "
            f"| {max(proofs) if proofs else float('nan'):.1f} |")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("-o", "--output", type=Path, required=True)
    parser.add_argument("--family", action="append", choices=list(FAMILIES))
    parser.add_argument("--instances", default="100-119")
    parser.add_argument("--horizon", type=int, default=None)
    parser.add_argument("--certify-time-limit", type=float, default=60.0)
    args = parser.parse_args(argv)
    instances = parse_seeds(args.instances)
    lines = [
        "| family | instances | feasible | infeasible | unknown | default robust and "
        "certified on feasible | median wall (s) | worst wall (s) | infeasible reported by "
        "default | worst wall, infeasible (s) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---|---:|",
    ]
    for family in args.family or list(FAMILIES):
        folder = args.output / family
        default, reference = run_family(folder, family, instances, args.horizon,
                                        args.certify_time_limit)
        lines.append(table_row(family, default, reference))
        print(lines[-1], file=sys.stderr, flush=True)
    text = "\n".join(lines) + "\n"
    (args.output / "summary.md").write_text(text, encoding="utf-8")
    print(text, end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
