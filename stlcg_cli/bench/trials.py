"""Run benchmark trials and keep their rows: resumable JSON lines, CSV and a summary table."""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import statistics
import time
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import SpecError
from .results import RowKey

if TYPE_CHECKING:
    from ..mission.model import Mission
    from ..mission.spaces import Theta
    from ..planning import PlanResult
    from .results import BenchFolder

#: Method labels of the paper's comparison: planner method plus overrides.
METHODS: dict[str, tuple[str, dict[str, Any]]] = {
    "cg": ("cg", {}),
    "cg2": ("cg", {"counterexamples": 2}),  # two counterexamples per round
    "dr32": ("dr", {"dr_examples": 32}),
    "dr64": ("dr", {"dr_examples": 64}),
    "nominal": ("nominal", {}),
    "mip": ("mip", {}),
}

COLUMNS = [
    "mission", "mission_id", "method", "seed", "success", "judge_rho", "internal_rho", "smooth_rho",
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
    mission_id: str | None = None  # set by run_bench: results.mission_id of the mission file

    def key(self) -> RowKey:
        """The key of this trial's row (``mission_id`` must be set)."""
        return (self.mission_id or "", self.method, self.seed)


def parse_seeds(text: str) -> list[int]:
    """'0-49' or '0,3,7-9' to a list of seeds."""
    from ..limits import COUNTS, SEED_MAX

    seeds: list[int] = []
    try:
        for part in text.split(","):
            lo, _, hi = part.strip().partition("-")
            first, last = int(lo), int(hi or lo)
            if last > SEED_MAX or len(seeds) + max(0, last - first + 1) > COUNTS["seeds"]:
                raise SpecError(f"--seeds {text!r}: more than {COUNTS['seeds']:,} seeds, or a "
                                f"seed above {SEED_MAX}")
            seeds.extend(range(first, last + 1))
    except SpecError:
        raise
    except ValueError:
        raise SpecError(f"--seeds takes a list such as 0-49 or 0,3,7-9, got {text!r}") from None
    if not seeds or min(seeds) < 0:
        raise SpecError(f"--seeds needs non-negative seeds, got {text!r}")
    return list(dict.fromkeys(seeds))


def parse_methods(text: str) -> list[str]:
    """'cg,dr32' to a list of method labels; repeats are merged."""
    methods = list(dict.fromkeys(m.strip() for m in text.split(",") if m.strip()))
    for m in methods:
        if m not in METHODS:
            from ..errors import did_you_mean

            raise SpecError(f"unknown method '{m}'{did_you_mean(m, list(METHODS))}; "
                            f"known: {', '.join(METHODS)}")
    return methods


def trial_identity(trial: Trial) -> dict[str, Any]:
    """What defines a trial's result besides its key: the mission file's sha256 and every
    planner setting, plus the judge and certify settings. Stored in each row; a resume
    compares them."""
    from dataclasses import asdict

    from ..judging import mission_digest
    from ..mission.loader import load_mission
    from ..planning import settings_for

    mission = load_mission(trial.mission)
    method, overrides = METHODS[trial.method]
    settings = settings_for(mission, {"method": method, **overrides, **dict(trial.options)})
    return {
        "mission_sha256": mission_digest(mission.text),
        "settings": asdict(settings),
        "judge": {"seed_offset": JUDGE_SEED_OFFSET},
        "certify_time_limit": trial.certify,
    }


def run_trial(trial: Trial, plans_dir: str | None = None) -> dict[str, Any]:
    """Plan one trial, judge it with the default falsifier and its own seed; one row."""
    from ..jaxsetup import init_jax

    init_jax(x64=True)
    import jax.numpy as jnp
    import numpy as np

    from ..io import finite_or_none
    from ..judging import write_plan
    from ..planning import falsifier_for, plan, problem_for, settings_for
    from ..problem import FalsifySettings

    mission = _mission(trial.mission)
    method, overrides = METHODS[trial.method]
    settings = settings_for(mission, {"method": method, **overrides, **dict(trial.options)})
    start = time.perf_counter()
    result = plan(mission, settings, seed=trial.seed)
    wall = time.perf_counter() - start
    theta = {k: np.asarray(v) for k, v in result.theta.items()}
    design = {k: jnp.asarray(v) for k, v in theta.items()}
    # the default adversary, with its own seed (shares the planner's compiled program when
    # the mission keeps the default adversary settings)
    judge = falsifier_for(problem_for(mission, settings), FalsifySettings(), design)
    verdict = judge(design, np.random.default_rng(JUDGE_SEED_OFFSET + trial.seed))
    label = trial.mission_id
    if plans_dir is not None:
        from .results import mission_id, plan_file_name

        label = label or mission_id(mission.name, trial.mission, Path(plans_dir).parent)
        write_plan(result, Path(plans_dir) / plan_file_name(label, trial.method, trial.seed))
    certified = _certify_columns(mission, design, trial)
    return {
        "mission": mission.name,
        "mission_id": label,
        "method": trial.method,
        "seed": trial.seed,
        **trial_identity(trial),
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


def _mission(path: str) -> Mission:
    """The mission in ``path``, one object per file content for the process: trials of the
    same mission then share its compiled programs (``planning.programs``)."""
    from ..mission.loader import load_mission
    from ..problem import kept

    data = Path(path).read_bytes()
    digest = hashlib.sha256(data).hexdigest()
    return kept(_MISSIONS, (str(Path(path).resolve()), digest), lambda: load_mission(path))


#: The owner of the kept missions (see ``_mission``).
_MISSIONS = object()


def _certify_columns(mission: Mission, theta: Theta, trial: Trial) -> dict[str, Any]:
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


def _mip_columns(result: PlanResult) -> dict[str, Any]:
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
    """Rows already in a results file, each checked (SpecError naming the line of one that
    is not a bench row); a torn line (a crash mid-write) and a repeated row are dropped."""
    from .results import read_results

    return read_results(path)[0]


def _identity_difference(row: dict[str, Any], identity: dict[str, Any]) -> str | None:
    """What differs between a stored row and the trial it would stand for, or None."""
    if "mission_sha256" not in row:
        return "the row was written without a mission hash (by an older stlplan)"
    if row["mission_sha256"] != identity["mission_sha256"]:
        return (f"the mission file changed (sha256 {row['mission_sha256'][:12]}... in the row, "
                f"{identity['mission_sha256'][:12]}... now)")
    old, new = row.get("settings") or {}, identity["settings"]
    changed = [k for k in sorted(set(old) | set(new)) if old.get(k) != new.get(k)]
    if changed:
        return "settings changed: " + ", ".join(
            f"{k} {old.get(k)!r} -> {new.get(k)!r}" for k in changed)
    if row.get("judge") != identity["judge"]:
        return "the judge's settings changed"
    if row.get("certify_time_limit") != identity["certify_time_limit"]:
        return (f"certify time limit {row.get('certify_time_limit')!r} -> "
                f"{identity['certify_time_limit']!r}")
    return None


def mission_labels(rows: Iterable[dict[str, Any]]) -> dict[str, str]:
    """How each mission (by :func:`results.row_key`'s first part) is shown: its name, or
    ``name (id)`` where two mission files share one name."""
    from .results import mission_key

    names: dict[str, str] = {}
    for r in rows:
        names.setdefault(mission_key(r), r["mission"])
    count: dict[str, int] = {}
    for name in names.values():
        count[name] = count.get(name, 0) + 1
    return {key: name if count[name] == 1 else f"{name} ({key.removeprefix('name:')})"
            for key, name in names.items()}


def group_rows(rows: Iterable[dict[str, Any]]) -> dict[tuple[str, str], list[dict[str, Any]]]:
    """Rows by (mission key, method), in order of first appearance."""
    from .results import mission_key

    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((mission_key(r), r["method"]), []).append(r)
    return groups


def summary_markdown(rows: Iterable[dict[str, Any]]) -> str:
    """Per mission and method: successes out of trials, mean/median time, median robustness."""
    from ..errors import printable

    rows = list(rows)
    labels = mission_labels(rows)
    lines = [
        "| mission | method | success | mean wall (s) | median wall (s) | median compile (s) "
        "| median judge rho | median examples |",
        "|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    for (key, method), group in group_rows(rows).items():

        def med(field: str, g: list[dict[str, Any]] = group) -> float:
            values = [float(r[field]) for r in g if r.get(field) is not None]
            return statistics.median(values) if values else math.nan

        mean_wall = statistics.mean(float(r["wall_s"]) for r in group)
        success = f"{sum(bool(r['success']) for r in group)}/{len(group)}"
        if any(r.get("mip_status") for r in group):
            # the paper's "feasible": the MIP's plan satisfies the spec on its own examples
            feasible = sum((r.get("mip_rho") or -1.0) > 0 for r in group)
            success += f" ({feasible} satisfy their examples)"
        if any(r.get("certified") for r in group):
            success += f", {sum(r.get('certified') == 'certified' for r in group)} certified"
        cells = [printable(text, lines=False).replace("|", "\\|")
                 for text in (labels[key], method)]
        lines.append(
            f"| {cells[0]} | {cells[1]} | {success} "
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
    restart: bool = False,
) -> list[dict[str, Any]]:
    """Run every trial not yet in ``out_dir/results.jsonl``; append each row as it ends.

    ``workers > 1`` runs trials in that many local worker processes (each compiles once per
    problem shape, helped by the persistent compilation cache); ``scheduler`` (an address
    such as ``tcp://host:8786``) sends each trial as a task to an existing Dask distributed
    cluster instead, whose workers need only this package installed. Plan files are written
    by the workers, so with a remote cluster ``out_dir`` should be on a shared file system.
    A resume checks every stored row against the trial it stands for (mission sha256 and
    every setting, :func:`trial_identity`) and refuses (SpecError) on any difference unless
    ``restart``, which discards the old rows. Repeated trials are run once. The folder is
    locked for the run (a second bench on it is refused); every row already in it is checked
    before any trial runs; a row is keyed by (mission id, method, seed), the id naming the
    mission file (``results.mission_id``: two missions with one name stay apart), and is
    never added twice. Only this process appends to the results file, one whole line at a
    time, after dropping a torn last line. Returns all rows.
    """
    from ..mission.loader import load_mission
    from .results import BenchFolder, mission_id

    with BenchFolder(out_dir) as folder:
        names = {t.mission: load_mission(t.mission).name for t in trials}
        ids = {path: mission_id(name, path, out_dir) for path, name in names.items()}
        trials = list(dict.fromkeys(replace(t, mission_id=ids[t.mission]) for t in trials))
        return _run_in(folder, trials, names, workers=workers, scheduler=scheduler,
                       connect_timeout=connect_timeout, on_row=on_row, restart=restart)


def _run_in(
    folder: BenchFolder,
    trials: list[Trial],
    names: dict[str, str],
    *,
    workers: int,
    scheduler: str | None,
    connect_timeout: float,
    on_row: Callable[[dict[str, Any], int, int], None] | None,
    restart: bool,
) -> list[dict[str, Any]]:
    """``run_bench`` inside its locked folder."""
    from ..io import write_atomic
    from .results import read_results, row_key

    results, plans, out_dir = folder.results, folder.plans, folder.path
    identities = {t: trial_identity(t) for t in trials}
    rows, torn = read_results(results)  # every row checked before any trial runs
    if restart and rows:
        rows, torn = [], True
    # rows written before mission ids: they take the id of the one mission here with their
    # name (the file is rewritten with it), so that they resume and summarise with it
    count = Counter(names.values())
    legacy = {"name:" + names[t.mission]: t.mission_id or "" for t in trials
              if count[names[t.mission]] == 1}
    for row in rows:
        if not row.get("mission_id") and "name:" + row["mission"] in legacy:
            row["mission_id"] = legacy["name:" + row["mission"]]
            torn = True
    wanted = {t.key(): t for t in trials}
    for row in rows:
        trial = wanted.get(row_key(row))
        if trial is None:
            continue
        why = _identity_difference(row, identities[trial])
        if why is not None:
            raise SpecError(
                f"{results} holds a row for {row['mission']} {row['method']} seed "
                f"{row['seed']} that does not match this run: {why}; use another --output "
                "folder, or --restart to discard the old rows"
            )
    folder.make_plans()
    if torn:  # rewrite without the torn line, so the next append starts on a fresh line
        write_atomic(results, "".join(json.dumps(r) + "\n" for r in rows))
    done = {row_key(r) for r in rows}
    todo = [t for t in trials if t.key() not in done]
    total = len(todo)

    def record(row: dict[str, Any], trial: Trial, index: int) -> None:
        row = {**row, "mission_id": trial.mission_id}
        if trial.key() in done:  # idempotent: a row that is there is never added again
            return
        folder.append(row)
        done.add(trial.key())
        rows.append(row)
        if on_row is not None:
            on_row(row, index, total)

    if scheduler is not None:
        try:
            from distributed import Client, as_completed
        except ImportError:
            raise SpecError("--scheduler needs Dask: pip install 'stlplan[dask]'") from None
        try:
            # distributed's Client and as_completed have unannotated signatures
            client = Client(scheduler, timeout=connect_timeout)  # type: ignore[no-untyped-call]
        except (OSError, TimeoutError) as err:
            raise SpecError(f"cannot reach the Dask scheduler at {scheduler}: {err}") from None
        with client:
            tasks = client.map(run_trial, todo, plans_dir=str(plans), pure=False)
            of_task = {task.key: trial for task, trial in zip(tasks, todo)}
            for i, task in enumerate(as_completed(tasks), 1):  # type: ignore[no-untyped-call]
                record(task.result(), of_task[task.key], i)
    elif workers <= 1:
        for i, trial in enumerate(todo, 1):
            record(run_trial(trial, str(plans)), trial, i)
    else:
        import concurrent.futures
        import multiprocessing

        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(max_workers=workers,
                                                    mp_context=context) as pool:
            futures = {pool.submit(run_trial, t, str(plans)): t for t in todo}
            for i, future in enumerate(concurrent.futures.as_completed(futures), 1):
                record(future.result(), futures[future], i)
    write_atomic(out_dir / "results.csv", rows_csv(rows))
    write_atomic(out_dir / "summary.md", summary_markdown(rows))
    return rows
