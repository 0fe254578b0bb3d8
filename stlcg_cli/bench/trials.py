"""Run benchmark trials and keep their rows: resumable JSON lines, CSV and a summary table."""

from __future__ import annotations

import csv
import io
import json
import statistics
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import SpecError

#: Method labels of the paper's comparison: planner method plus overrides.
METHODS: dict[str, tuple[str, dict[str, Any]]] = {
    "cg": ("cg", {}),
    "dr32": ("dr", {"dr_examples": 32}),
    "dr64": ("dr", {"dr_examples": 64}),
    "nominal": ("nominal", {}),
    "mip": ("mip", {}),
}

COLUMNS = [
    "mission", "method", "seed", "success", "judge_rho", "internal_rho", "smooth_rho",
    "examples", "rounds", "effort", "compile_s", "optimise_s", "wall_s", "status",
    "mip_status", "mip_gap", "mip_claimed_rho", "mip_rho", "mip_binary", "mip_time_limit",
    "certified", "certify_lower", "certify_upper", "certify_s", "judge_margin",
]

#: The judge's seed for a trial is JUDGE_SEED_OFFSET + the trial's seed: never the planner's.
JUDGE_SEED_OFFSET = 1000


@dataclass(frozen=True)
class Trial:
    mission: str  # path of the mission file
    method: str  # a key of METHODS
    seed: int
    options: tuple[tuple[str, Any], ...] = ()  # planner overrides, e.g. mip_time_limit
    certify: float | None = None  # certify the plan with this time limit (s); None: do not

    def key(self, mission_name: str) -> tuple[str, str, int]:
        return (mission_name, self.method, self.seed)


def parse_seeds(text: str) -> list[int]:
    """'0-49' or '0,3,7-9' to a list of seeds."""
    seeds: list[int] = []
    try:
        for part in text.split(","):
            lo, _, hi = part.strip().partition("-")
            seeds.extend(range(int(lo), int(hi or lo) + 1))
    except ValueError:
        raise SpecError(f"--seeds takes a list such as 0-49 or 0,3,7-9, got {text!r}") from None
    if not seeds or min(seeds) < 0:
        raise SpecError(f"--seeds needs non-negative seeds, got {text!r}")
    return list(dict.fromkeys(seeds))


def parse_methods(text: str) -> list[str]:
    methods = [m.strip() for m in text.split(",") if m.strip()]
    for m in methods:
        if m not in METHODS:
            from ..errors import did_you_mean

            raise SpecError(f"unknown method '{m}'{did_you_mean(m, list(METHODS))}; "
                            f"known: {', '.join(METHODS)}")
    return methods


def run_trial(trial: Trial, plans_dir: str | None = None) -> dict[str, Any]:
    """Plan one trial, judge it with the default falsifier and its own seed; one row."""
    from ..cli.jaxsetup import init_jax

    init_jax(x64=True)
    import numpy as np

    from ..io import finite_or_none
    from ..mission.loader import load_mission
    from ..planning.falsify import Falsifier, FalsifySettings
    from ..planning.planfile import write_plan
    from ..planning.planner import plan, settings_for
    from ..planning.problem import make_problem

    mission = load_mission(trial.mission)
    method, overrides = METHODS[trial.method]
    settings = settings_for(mission, {"method": method, **overrides, **dict(trial.options)})
    start = time.perf_counter()
    result = plan(mission, settings, seed=trial.seed)
    wall = time.perf_counter() - start
    judge = Falsifier(make_problem(mission, settings.smoothing), FalsifySettings())
    theta = {k: np.asarray(v) for k, v in result.theta.items()}
    verdict = judge(theta, np.random.default_rng(JUDGE_SEED_OFFSET + trial.seed))
    if plans_dir is not None:
        write_plan(result, Path(plans_dir) / f"{mission.name}-{trial.method}-{trial.seed}.json")
    certified = _certify_columns(mission, theta, trial)
    return {
        "mission": mission.name,
        "method": trial.method,
        "seed": trial.seed,
        "success": verdict.robust,  # the spec and every hard constraint
        "judge_rho": verdict.rho,
        "judge_margin": finite_or_none(verdict.worst_margin),  # None: no constraints
        "internal_rho": result.worst.rho,
        "smooth_rho": verdict.rho_smooth,
        "examples": len(result.examples),
        "rounds": len(result.history),
        "effort": result.effort_nominal,
        "compile_s": result.compile_seconds,
        "optimise_s": result.optimise_seconds,
        "wall_s": wall,
        "status": result.status,
        **_mip_columns(result),
        **certified,
    }


def _certify_columns(mission, theta, trial: Trial) -> dict[str, Any]:
    """The certifier's verdict on the plan (None when not asked for)."""
    if trial.certify is None:
        return {"certified": None, "certify_lower": None, "certify_upper": None,
                "certify_s": None}
    from ..certify import certify_plan
    from ..errors import SpecError
    from ..io import finite_or_none

    try:
        result = certify_plan(mission, theta, time_limit=trial.certify,
                              seed=JUDGE_SEED_OFFSET + trial.seed)
    except SpecError as err:  # a model the interval engine cannot bound
        return {"certified": f"unsupported: {err}", "certify_lower": None,
                "certify_upper": None, "certify_s": None}
    return {
        "certified": result.verdict,
        "certify_lower": finite_or_none(result.lower),
        "certify_upper": finite_or_none(result.upper),
        "certify_s": result.seconds,
    }


def _mip_columns(result) -> dict[str, Any]:
    """The mixed-integer solve's columns (None for the other methods)."""
    from ..io import finite_or_none

    report = result.mip
    if report is None:
        return {k: None for k in ("mip_status", "mip_gap", "mip_claimed_rho", "mip_rho",
                                  "mip_binary", "mip_time_limit")}
    return {
        "mip_status": report.status,
        "mip_gap": finite_or_none(report.gap),
        "mip_claimed_rho": finite_or_none(report.claimed_rho),
        "mip_rho": finite_or_none(min(report.resimulated_rho)),
        "mip_binary": report.binary,
        "mip_time_limit": report.time_limit,
    }


def read_rows(path: Path) -> list[dict[str, Any]]:
    """Rows already in a results file; a torn last line (a crash mid-write) is dropped."""
    if not path.exists():
        return []
    rows = []
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return rows


def summary_markdown(rows: Iterable[dict[str, Any]]) -> str:
    """Per mission and method: successes out of trials, mean/median time, median robustness."""
    rows = list(rows)
    lines = [
        "| mission | method | success | mean wall (s) | median wall (s) | median compile (s) "
        "| median judge rho | median examples |",
        "|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    for key in dict.fromkeys((r["mission"], r["method"]) for r in rows):
        group = [r for r in rows if (r["mission"], r["method"]) == key]

        def med(field: str, g: list = group) -> float:
            return statistics.median(float(r[field]) for r in g)

        mean_wall = statistics.mean(float(r["wall_s"]) for r in group)
        success = f"{sum(bool(r['success']) for r in group)}/{len(group)}"
        if any(r.get("mip_status") for r in group):
            # the paper's "feasible": the MIP's plan satisfies the spec on its own examples
            feasible = sum((r.get("mip_rho") or -1.0) > 0 for r in group)
            success += f" ({feasible} satisfy their examples)"
        if any(r.get("certified") for r in group):
            success += f", {sum(r.get('certified') == 'certified' for r in group)} certified"
        lines.append(
            f"| {key[0]} | {key[1]} | {success} "
            f"| {mean_wall:.1f} | {med('wall_s'):.1f} | {med('compile_s'):.1f} "
            f"| {med('judge_rho'):.3f} | {med('examples'):.0f} |"
        )
    return "\n".join(lines) + "\n"


def rows_csv(rows: Iterable[dict[str, Any]]) -> str:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=COLUMNS, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for r in rows:
        writer.writerow(r)
    return buf.getvalue()


def run_bench(
    trials: list[Trial],
    out_dir: Path,
    *,
    workers: int = 1,
    scheduler: str | None = None,
    connect_timeout: float = 30.0,
    on_row: Callable[[dict[str, Any], int, int], None] | None = None,
) -> list[dict[str, Any]]:
    """Run every trial not yet in ``out_dir/results.jsonl``; append each row as it ends.

    ``workers > 1`` runs trials in that many local worker processes (each compiles once per
    problem shape, helped by the persistent compilation cache); ``scheduler`` (an address
    such as ``tcp://host:8786``) sends each trial as a task to an existing Dask distributed
    cluster instead, whose workers need only this package installed. Plan files are written
    by the workers, so with a remote cluster ``out_dir`` should be on a shared file system.
    Returns all rows.
    """
    from ..io import write_atomic
    from ..mission.loader import load_mission

    out_dir.mkdir(parents=True, exist_ok=True)
    plans = out_dir / "plans"
    plans.mkdir(exist_ok=True)
    results = out_dir / "results.jsonl"
    rows = read_rows(results)
    done = {(r["mission"], r["method"], int(r["seed"])) for r in rows}
    names = {t.mission: load_mission(t.mission).name for t in trials}
    todo = [t for t in trials if t.key(names[t.mission]) not in done]
    total = len(todo)

    def record(row: dict[str, Any], index: int) -> None:
        with results.open("a", encoding="utf-8") as handle:
            handle.write(json.dumps(row) + "\n")
            handle.flush()
        rows.append(row)
        if on_row is not None:
            on_row(row, index, total)

    if scheduler is not None:
        try:
            from distributed import Client, as_completed
        except ImportError:
            raise SpecError("--scheduler needs Dask: pip install 'stlplan[dask]'") from None
        try:
            client = Client(scheduler, timeout=connect_timeout)
        except (OSError, TimeoutError) as err:
            raise SpecError(f"cannot reach the Dask scheduler at {scheduler}: {err}") from None
        with client:
            futures = client.map(run_trial, todo, plans_dir=str(plans), pure=False)
            for i, future in enumerate(as_completed(futures), 1):
                record(future.result(), i)
    elif workers <= 1:
        for i, trial in enumerate(todo, 1):
            record(run_trial(trial, str(plans)), i)
    else:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed

        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            futures = [pool.submit(run_trial, t, str(plans)) for t in todo]
            for i, future in enumerate(as_completed(futures), 1):
                record(future.result(), i)
    write_atomic(out_dir / "results.csv", rows_csv(rows))
    write_atomic(out_dir / "summary.md", summary_markdown(rows))
    return rows
