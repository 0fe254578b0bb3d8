"""Benchmark trials: rows, resuming, summaries, worker processes and the CLI."""

from __future__ import annotations

import csv
import io
import json

import pytest
from typer.testing import CliRunner

from stlcg_cli.bench.trials import (
    Trial,
    parse_methods,
    parse_seeds,
    read_rows,
    run_bench,
    summary_markdown,
)
from stlcg_cli.cli.app import app
from stlcg_cli.errors import SpecError
from tests.helpers import SMALL


@pytest.fixture(scope="module")
def mission(tmp_path_factory):
    path = tmp_path_factory.mktemp("bench") / "small.yaml"
    path.write_text(SMALL)
    return path


def test_parse_seeds_and_methods():
    assert parse_seeds("0-3,7,9-10") == [0, 1, 2, 3, 7, 9, 10]
    with pytest.raises(SpecError):
        parse_seeds("a-b")
    assert parse_methods("cg, dr32") == ["cg", "dr32"]
    with pytest.raises(SpecError, match="did you mean 'dr32'"):
        parse_methods("dr23")


def test_run_bench_rows_resume_and_summary(mission, tmp_path):
    out = tmp_path / "results"
    trials = [Trial(str(mission), m, s) for m in ("cg", "nominal") for s in (0, 1)]
    seen = []
    rows = run_bench(trials, out, on_row=lambda row, i, n: seen.append((i, n)))
    assert seen == [(1, 4), (2, 4), (3, 4), (4, 4)]
    assert len(rows) == 4
    by = {(r["method"], r["seed"]): r for r in rows}
    assert all(by[("cg", s)]["success"] for s in (0, 1))
    assert not any(by[("nominal", s)]["success"] for s in (0, 1))
    assert all(r["judge_rho"] > 0 for r in rows if r["success"])
    assert len(list((out / "plans").glob("*.json"))) == 4
    table = list(csv.DictReader(io.StringIO((out / "results.csv").read_text())))
    assert len(table) == 4 and table[0]["mission"] == "small-reach"
    summary = (out / "summary.md").read_text()
    assert "| small-reach | cg | 2/2 |" in summary
    assert "| small-reach | nominal | 0/2 |" in summary
    # resuming: a torn last line (a crash mid-write) is ignored; done trials are skipped
    with (out / "results.jsonl").open("a") as handle:
        handle.write('{"mission": "small-rea')
    assert len(read_rows(out / "results.jsonl")) == 4
    calls = []
    again = run_bench([*trials, Trial(str(mission), "cg", 2)], out,
                      on_row=lambda row, i, n: calls.append((row["seed"], n)))
    assert calls == [(2, 1)]
    assert len(again) == 5


def test_run_bench_in_worker_processes(mission, tmp_path):
    out = tmp_path / "parallel"
    rows = run_bench([Trial(str(mission), "cg", s) for s in (3, 4)], out, workers=2)
    assert sorted(r["seed"] for r in rows) == [3, 4]
    assert all(r["success"] for r in rows)
    lines = (out / "results.jsonl").read_text().splitlines()
    assert len(lines) == 2 and all(json.loads(line)["method"] == "cg" for line in lines)


def test_summary_markdown_counts():
    rows = [
        {"mission": "m", "method": "cg", "success": True, "wall_s": 2.0, "compile_s": 1.0,
         "judge_rho": 0.1, "examples": 10},
        {"mission": "m", "method": "cg", "success": False, "wall_s": 4.0, "compile_s": 1.0,
         "judge_rho": -0.1, "examples": 12},
    ]
    text = summary_markdown(rows)
    assert "| m | cg | 1/2 | 3.0 | 3.0 | 1.0 | 0.000 | 11 |" in text


def test_bench_cli(mission, tmp_path):
    out = tmp_path / "cli"
    result = CliRunner().invoke(app, ["bench", str(mission), "--methods", "nominal",
                                      "--seeds", "0", "-o", str(out), "--quiet"])
    assert result.exit_code == 0, result.output
    assert "| small-reach | nominal | 0/1 |" in result.stdout
    bad = CliRunner().invoke(app, ["bench", str(mission), "--methods", "mip2"])
    assert bad.exit_code == 2 and "unknown method" in bad.stderr


def test_run_bench_on_a_dask_cluster(mission, tmp_path):
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        out = tmp_path / "dask"
        rows = run_bench([Trial(str(mission), "nominal", s) for s in (0, 1)], out,
                         scheduler=cluster.scheduler_address)
    assert sorted(r["seed"] for r in rows) == [0, 1]
    assert not any(r["success"] for r in rows)
    assert len(list((out / "plans").glob("*.json"))) == 2


def test_unreachable_scheduler_is_bad_input(mission, tmp_path):
    with pytest.raises(SpecError, match="cannot reach the Dask scheduler"):
        run_bench([Trial(str(mission), "nominal", 0)], tmp_path / "x",
                  scheduler="tcp://127.0.0.1:9", connect_timeout=2.0)


def test_bench_certify_column_agrees_with_the_judge(mission, tmp_path):
    out = tmp_path / "certify"
    result = CliRunner().invoke(app, ["bench", str(mission), "--methods", "nominal,cg",
                                      "--seeds", "0", "-o", str(out), "--quiet", "--certify",
                                      "--certify-time-limit", "30"])
    assert result.exit_code == 0, result.output
    rows = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    assert {r["method"] for r in rows} == {"nominal", "cg"}
    for r in rows:
        assert r["certified"] in ("certified", "violated", "inconclusive")
        assert r["certify_lower"] <= r["certify_upper"] + 1e-12
        if r["certified"] == "certified":  # a proof over the box: no judge can break it
            assert r["success"] and r["certify_lower"] > 0
            assert r["judge_rho"] >= r["certify_lower"] - 1e-9
        if not r["success"]:
            assert r["certified"] != "certified"
    nominal = next(r for r in rows if r["method"] == "nominal")
    assert nominal["certified"] == "violated"  # the judge broke it, so certify must too
    assert "certified" in (out / "summary.md").read_text()


def _fake_runs(monkeypatch):
    """run_trial replaced by a cheap stand-in that still stores the real identity."""
    import stlcg_cli.bench.trials as trials_module

    calls = []

    def fake(trial, plans_dir=None):
        calls.append((trial.method, trial.seed))
        return {"mission": "small-reach", "method": trial.method, "seed": trial.seed,
                **trials_module.trial_identity(trial), "success": True, "judge_rho": 0.1,
                "internal_rho": 0.1, "smooth_rho": 0.1, "examples": 1, "rounds": 1,
                "effort": 0.0, "compile_s": 0.0, "optimise_s": 0.0, "wall_s": 0.0,
                "status": "robust"}

    monkeypatch.setattr(trials_module, "run_trial", fake)
    return calls


def test_resume_refuses_a_changed_mission_or_settings(tmp_path, monkeypatch):
    calls = _fake_runs(monkeypatch)
    mission = tmp_path / "m.yaml"
    mission.write_text(SMALL)
    out = tmp_path / "results"
    run_bench([Trial(str(mission), "cg", 0)], out)
    assert calls == [("cg", 0)]
    row = read_rows(out / "results.jsonl")[0]
    assert len(row["mission_sha256"]) == 64 and row["settings"]["method"] == "cg"
    # same mission and settings: resumed, nothing rerun
    run_bench([Trial(str(mission), "cg", 0)], out)
    assert calls == [("cg", 0)]
    # the mission edited under the same name: refused, naming the difference
    mission.write_text(SMALL.replace("smoothing: 200", "smoothing: 300"))
    with pytest.raises(SpecError, match="mission file changed"):
        run_bench([Trial(str(mission), "cg", 0)], out)
    # settings changed through a trial option
    mission.write_text(SMALL)
    with pytest.raises(SpecError, match="settings changed: mip_time_limit"):
        run_bench([Trial(str(mission), "cg", 0, (("mip_time_limit", 5.0),))], out)
    # told to start over: the old rows go, the trial runs again
    mission.write_text(SMALL.replace("smoothing: 200", "smoothing: 300"))
    rows = run_bench([Trial(str(mission), "cg", 0)], out, restart=True)
    assert calls == [("cg", 0), ("cg", 0)] and len(rows) == 1
    assert rows[0]["settings"]["smoothing"] == 300


def test_torn_line_is_dropped_before_appending_and_repeats_merge(tmp_path, monkeypatch):
    calls = _fake_runs(monkeypatch)
    mission = tmp_path / "m.yaml"
    mission.write_text(SMALL)
    out = tmp_path / "results"
    run_bench([Trial(str(mission), "cg", 0)], out)
    with (out / "results.jsonl").open("a") as handle:
        handle.write('{"mission": "small-rea')  # a crash mid-write
    rows = run_bench([Trial(str(mission), "cg", s) for s in (0, 1, 1)], out)
    assert calls == [("cg", 0), ("cg", 1)]  # seed 1 asked twice, run once
    lines = (out / "results.jsonl").read_text().splitlines()
    assert len(lines) == 2 and all(json.loads(line)["mission"] == "small-reach" for line in lines)
    assert [r["seed"] for r in rows] == [0, 1]
    assert parse_methods("cg,cg,dr32,cg") == ["cg", "dr32"]


def test_a_hostile_mission_name_keeps_its_plan_inside_the_folder(tmp_path):
    work = tmp_path / "deep" / "work"
    work.mkdir(parents=True)
    mission = work / "m.yaml"
    mission.write_text(SMALL.replace("name: small-reach", "name: ../../a/b"))
    out = work / "out"
    rows = run_bench([Trial(str(mission), "nominal", 0)], out)
    assert rows[0]["mission"] == "../../a/b"
    plans = list((out / "plans").iterdir())
    assert len(plans) == 1 and plans[0].name.startswith("a_b-") and plans[0].is_file()
    assert sorted(p.name for p in tmp_path.rglob("*.json")) == [plans[0].name]
