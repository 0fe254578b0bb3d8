"""A bench folder as input: rows checked before any trial, the lock, links, names of plans."""

from __future__ import annotations

import json
import os
import stat
import threading
from pathlib import Path

import pytest

from stlcg_cli.bench.results import (
    BenchFolder,
    mission_id,
    plan_file_name,
    read_results,
    row_problem,
)
from stlcg_cli.bench.trials import Trial, read_rows, run_bench
from stlcg_cli.errors import SpecError
from tests.helpers import SMALL, invoke

REPO = Path(__file__).resolve().parents[2]

ROW = {"mission": "m", "method": "cg", "seed": 0, "success": True, "judge_rho": 0.1,
       "wall_s": 1.0, "compile_s": 0.5, "examples": 3}


def _fake_runs(monkeypatch, wait: threading.Event | None = None):
    """run_trial replaced by a cheap stand-in that still stores the real identity."""
    import stlcg_cli.bench.trials as trials_module

    calls = []

    def fake(trial, plans_dir=None):
        calls.append((trial.method, trial.seed))
        if wait is not None:
            assert wait.wait(30)
        return {**ROW, "mission": "small-reach", "method": trial.method, "seed": trial.seed,
                **trials_module.trial_identity(trial), "status": "robust"}

    monkeypatch.setattr(trials_module, "run_trial", fake)
    return calls


@pytest.mark.parametrize("name", ["../../X", "a/b", "/etc/passwd", "..", "", "é\ud800\n::x",
                                  "x" * 500])
def test_plan_file_names_stay_in_plans_and_tell_missions_apart(tmp_path, name):
    first = mission_id(name, tmp_path / "one" / "m.yaml", tmp_path / "out")
    second = mission_id(name, tmp_path / "two" / "m.yaml", tmp_path / "out")
    assert first != second
    for label in (first, second):
        file = plan_file_name(label, "dr32", 7)
        assert "/" not in file and not file.startswith(".") and len(file) < 80
        assert (tmp_path / "out" / "plans" / file).resolve().parent == \
            (tmp_path / "out" / "plans").resolve()
    # the same file seen from the same folder keeps its id, however it is spelled
    assert mission_id(name, tmp_path / "one" / "." / "m.yaml", tmp_path / "out") == first


@pytest.mark.parametrize("change, fragment", [
    ({"seed": "x"}, "seed must be an integer"),
    ({"seed": 1e400}, "seed must be an integer"),
    ({"seed": [0]}, "seed must be an integer"),
    ({"seed": True}, "seed must be an integer"),
    ({"seed": 2**64}, "seed must be an integer"),
    ({"wall_s": None}, "wall_s must be a number"),
    ({"wall_s": "slow"}, "wall_s must be a number"),
    ({"judge_rho": [1]}, "judge_rho must be a number"),
    ({"mission": 3}, "mission must be a non-empty string"),
    ({"success": "yes"}, "success must be true or false"),
    ({"settings": []}, "settings must be dict"),
    ({"mip_rho": "high"}, "mip_rho must be"),
])
def test_a_malformed_row_is_named_by_its_line(tmp_path, change, fragment):
    path = tmp_path / "results.jsonl"
    row = {**ROW, **change}
    if change.get("wall_s") is None and "wall_s" in change:
        del row["wall_s"]
    path.write_text(json.dumps(ROW) + "\n" + json.dumps(row) + "\n")
    with pytest.raises(SpecError, match=f"results.jsonl:2: not a bench row: {fragment}"):
        read_results(path)


def test_rows_that_are_not_objects_or_nest_too_deeply_are_refused(tmp_path):
    path = tmp_path / "results.jsonl"
    for line in ("[1, 2]", '"row"', "[" * 100_000 + "]" * 100_000):
        path.write_text(line + "\n")
        with pytest.raises(SpecError, match=r"results.jsonl:1"):
            read_results(path)
    assert row_problem(ROW) is None


@pytest.mark.parametrize("kind", ["fifo", "zero", "link"])
def test_results_that_are_not_a_file_in_the_folder_are_refused_unread(tmp_path, kind):
    folder = tmp_path / "bench"
    folder.mkdir()
    path = folder / "results.jsonl"
    outside = tmp_path / "outside.jsonl"
    outside.write_text(json.dumps(ROW) + "\n")
    if kind == "fifo":
        os.mkfifo(path)  # reading it would hang
    elif kind == "zero":  # a private /dev/zero (1, 5): endless bytes
        os.mknod(path, stat.S_IFCHR | 0o600, os.makedev(1, 5))
    else:
        path.symlink_to(outside)
    with pytest.raises(SpecError):
        read_results(path)
    result = invoke("plot", str(folder), "-o", str(tmp_path / "b.png"))
    assert result.exit_code == 2, result.stderr
    assert outside.read_text() == json.dumps(ROW) + "\n"


def test_a_symlinked_results_file_or_plans_folder_is_refused_before_any_trial(tmp_path,
                                                                             monkeypatch):
    calls = _fake_runs(monkeypatch)
    mission = tmp_path / "m.yaml"
    mission.write_text(SMALL)
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "r.jsonl").write_text("")
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.jsonl").symlink_to(outside / "r.jsonl")
    with pytest.raises(SpecError, match="symbolic link"):
        run_bench([Trial(str(mission), "cg", 0)], out)
    (out / "results.jsonl").unlink()
    (out / "plans").symlink_to(outside)
    with pytest.raises(SpecError, match="symbolic link"):
        run_bench([Trial(str(mission), "cg", 0)], out)
    assert calls == [] and (outside / "r.jsonl").read_text() == ""


def test_malformed_rows_fail_before_any_trial_runs(tmp_path, monkeypatch):
    calls = _fake_runs(monkeypatch)
    mission = tmp_path / "m.yaml"
    mission.write_text(SMALL)
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.jsonl").write_text(json.dumps({**ROW, "seed": "x"}) + "\n")
    with pytest.raises(SpecError, match=r"results.jsonl:1: not a bench row"):
        run_bench([Trial(str(mission), "cg", 0)], out)
    assert calls == [] and sorted(p.name for p in out.iterdir()) == ["results.jsonl"]
    result = invoke("bench", str(mission), "--methods", "cg", "--seeds", "0", "-o", str(out))
    assert result.exit_code == 2 and "not a bench row" in result.stderr


def test_a_second_bench_on_a_locked_folder_is_refused(tmp_path, monkeypatch):
    release = threading.Event()
    calls = _fake_runs(monkeypatch, wait=release)
    mission = tmp_path / "m.yaml"
    mission.write_text(SMALL)
    out = tmp_path / "out"
    first = threading.Thread(target=run_bench,
                             args=([Trial(str(mission), "cg", s) for s in range(5)], out))
    first.start()
    try:
        for _ in range(200):  # until the first bench is inside its first trial
            if calls:
                break
            threading.Event().wait(0.05)
        with pytest.raises(SpecError, match="another stlplan bench is writing"):
            run_bench([Trial(str(mission), "cg", s) for s in range(5)], out)
        result = invoke("bench", str(mission), "--methods", "cg", "--seeds", "0-4", "-o",
                        str(out), "--quiet")
        assert result.exit_code == 2 and "another stlplan bench" in result.stderr
    finally:
        release.set()
        first.join(60)
    lines = (out / "results.jsonl").read_text().splitlines()
    assert len(lines) == 5 and len(calls) == 5
    # the lock went with the first bench: a resume runs nothing and adds nothing
    assert len(run_bench([Trial(str(mission), "cg", s) for s in range(5)], out)) == 5
    assert len(calls) == 5 and len((out / "results.jsonl").read_text().splitlines()) == 5


def test_rows_repeated_by_an_old_concurrent_run_merge_to_one_per_trial(tmp_path, monkeypatch):
    calls = _fake_runs(monkeypatch)
    mission = tmp_path / "m.yaml"
    mission.write_text(SMALL)
    out = tmp_path / "out"
    run_bench([Trial(str(mission), "cg", s) for s in range(5)], out)
    lines = (out / "results.jsonl").read_text().splitlines()
    (out / "results.jsonl").write_text("\n".join(lines + lines[:3]) + "\n")  # 8 rows, 5 trials
    assert len(read_rows(out / "results.jsonl")) == 5
    rows = run_bench([Trial(str(mission), "cg", s) for s in range(5)], out)
    assert len(rows) == 5 and len(calls) == 5
    assert len((out / "results.jsonl").read_text().splitlines()) == 5


def test_two_missions_with_one_name_keep_their_own_rows(tmp_path, monkeypatch):
    calls = _fake_runs(monkeypatch)
    for sub in ("a", "b"):
        (tmp_path / sub).mkdir()
        (tmp_path / sub / "m.yaml").write_text(SMALL.replace("max_rounds: 6", f"max_rounds: "
                                                             f"{6 if sub == 'a' else 5}"))
    trials = [Trial(str(tmp_path / sub / "m.yaml"), "cg", 0) for sub in ("a", "b")]
    out = tmp_path / "out"
    rows = run_bench(trials, out)
    assert len(rows) == 2 and len({r["mission_id"] for r in rows}) == 2
    again = run_bench(trials, out)  # resumed, not refused as a changed mission
    assert len(again) == 2 and len(calls) == 2
    summary = (out / "summary.md").read_text()
    assert summary.count("| small-reach (small-reach-") == 2


def test_rows_from_before_mission_ids_still_resume(tmp_path, monkeypatch):
    calls = _fake_runs(monkeypatch)
    mission = tmp_path / "m.yaml"
    mission.write_text(SMALL)
    out = tmp_path / "out"
    run_bench([Trial(str(mission), "cg", 0)], out)
    old = [{k: v for k, v in json.loads(line).items() if k != "mission_id"}
           for line in (out / "results.jsonl").read_text().splitlines()]
    (out / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in old))
    rows = run_bench([Trial(str(mission), "cg", 0), Trial(str(mission), "cg", 1)], out)
    assert len(rows) == 2 and calls == [("cg", 0), ("cg", 1)]  # seed 0 resumed
    assert len({r["mission_id"] for r in read_rows(out / "results.jsonl")}) == 1  # upgraded
    assert (out / "summary.md").read_text().count("| small-reach | cg | 2/2 |") == 1


@pytest.mark.parametrize("kind", ["file", "parent-file", "read-only", "mkdir-fails"])
def test_a_bench_output_that_cannot_be_a_folder_is_refused_first(tmp_path, monkeypatch, kind):
    calls = _fake_runs(monkeypatch)
    mission = tmp_path / "m.yaml"
    mission.write_text(SMALL)
    afile = tmp_path / "afile"
    afile.write_text("")
    out = {"file": afile, "parent-file": afile / "out"}.get(kind, tmp_path / "locked" / "out")
    if kind == "read-only":  # root writes anywhere: the access test says no
        real = os.access
        monkeypatch.setattr(os, "access", lambda p, mode, **kw: False
                            if str(p) == str(tmp_path) else real(p, mode, **kw))
    if kind == "mkdir-fails":
        def refuse(self, *args, **kwargs):
            raise PermissionError(13, "Permission denied")

        monkeypatch.setattr(Path, "mkdir", refuse)
    with pytest.raises(SpecError, match="--output"):
        run_bench([Trial(str(mission), "cg", 0)], out)
    if kind != "mkdir-fails":
        result = invoke("bench", str(mission), "--methods", "cg", "--seeds", "0", "-o",
                        str(out))
        assert result.exit_code == 2 and "--output" in result.stderr
    assert calls == []


def test_a_bench_folder_of_too_many_missions_is_refused_quickly(tmp_path):
    import time

    folder = tmp_path / "bench"
    folder.mkdir()
    (folder / "results.jsonl").write_text("".join(
        json.dumps({**ROW, "mission": f"m{i}"}) + "\n" for i in range(20_000)))
    start = time.perf_counter()
    result = invoke("plot", str(folder), "-o", str(tmp_path / "b.png"))
    assert result.exit_code == 2 and "PLOT_MISSIONS" in result.stderr
    assert time.perf_counter() - start < 20


def test_every_bench_folder_in_the_repository_reads_cleanly():
    folders = sorted(REPO.glob("benchmarks/results/**/results.jsonl"))
    assert folders
    for path in folders:
        assert read_rows(path)


def test_the_folder_lock_is_released_on_exit(tmp_path):
    with BenchFolder(tmp_path / "b"), pytest.raises(SpecError, match="another stlplan"):
        BenchFolder(tmp_path / "b").__enter__()
    with BenchFolder(tmp_path / "b") as again:
        assert not again.plans.exists()  # made only when trials are about to run
        again.make_plans()
        assert again.plans.is_dir()
