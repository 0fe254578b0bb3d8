"""`stlplan bench --family`: generated instances, benched, with a table per family."""

from __future__ import annotations

import json

from tests.helpers import run_cli as run


def test_a_family_of_blocked_starts_is_reported_infeasible(tmp_path):
    # narrow passage instances 1 and 5 start inside obstacles: no plan exists, and the
    # interval bound says so before any planning
    out = tmp_path / "bench"
    result = run("bench", "--family", "narrow-passage", "--instances", "1,5", "-o", out, "-q")
    assert result.exit_code == 0, result.output
    rows = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    assert {r["mission"] for r in rows} == {"narrow-passage-T25-s1", "narrow-passage-T25-s5"}
    assert all(r["status"] == "infeasible" and not r["success"] for r in rows)
    assert all(r["method"] == "cg" and r["seed"] == 0 for r in rows)
    assert sorted(p.name for p in (out / "missions").iterdir()) == [
        "narrow-passage-T25-s1.yaml", "narrow-passage-T25-s5.yaml"]
    summary = (out / "summary.md").read_text()
    assert "| narrow-passage-T25 | 2 | 0 | 2 | 0 |" in summary
    assert "| narrow-passage-T25 | 2 | 0 | 2 | 0 |" in result.stdout


def test_bad_family_parameters_are_refused_before_any_work(tmp_path):
    out = tmp_path / "nothing"
    result = run("bench", "--family", "narow-passage", "-o", out, "-q")
    assert result.exit_code == 2 and "did you mean 'narrow-passage'" in result.output
    result = run("bench", "--family", "door-puzzle", "--size", "9", "-o", out, "-q")
    assert result.exit_code == 2 and "key/door pairs" in result.output
    assert not out.exists()
