"""`stlplan plan --method mip` and `stlplan bench --methods mip` through the command line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytest.importorskip("highspy")

from tests.helpers import REACH_AVOID
from tests.helpers import run_cli as run

SCHEMA = Path(__file__).parents[2] / "stlcg_cli" / "schemas" / "plan.schema.json"
FAST = "planner: {adversary_iterations: 20}\n"


@pytest.fixture(scope="module")
def mission(tmp_path_factory):
    path = tmp_path_factory.mktemp("mip") / "mini.yaml"
    path.write_text(REACH_AVOID + FAST)
    return path


@pytest.fixture(scope="module")
def mip_plan(mission):
    out = mission.parent / "mip.plan.json"
    result = run("plan", mission, "--method", "mip", "--time-limit", "30", "--facets", "24",
                 "-o", out, "--quiet", "--json")
    assert result.exit_code in (0, 1), result.output
    return out, json.loads(result.stdout), result.exit_code


def test_plan_mip_reports_the_solve(mip_plan):
    _out, summary, code = mip_plan
    mip = summary["mip"]
    assert mip["status"] == "optimal" and mip["has_solution"]
    assert mip["facets"] == 24 and mip["examples"] == 1
    assert mip["binary"] > 0 and mip["continuous"] > 0 and mip["constraints"] > 0
    assert mip["resimulated_rho"][0] >= mip["claimed_rho"] - 1e-6
    assert mip["solver"].startswith("HiGHS")
    assert summary["method"] == "mip"
    # the exit code is the falsifier's verdict, as for every other method
    assert code == (0 if summary["worst_case"]["rho_exact"] > 0 else 1)


def test_mip_plan_file_validates_and_verifies(mip_plan):
    jsonschema = pytest.importorskip("jsonschema")
    out, _summary, _ = mip_plan
    doc = json.loads(out.read_text())
    jsonschema.validate(doc, json.loads(SCHEMA.read_text()))
    assert doc["method"] == "mip" and doc["mip"]["time_limit"] == 30
    result = run("verify", out, "--samples", "20", "--json")
    assert result.exit_code in (0, 1), result.output


def test_mip_examples_and_gain_from_files(mission, tmp_path):
    chis = tmp_path / "chis.json"
    chis.write_text(json.dumps([{"px": -0.05, "py": 0.05}, {"px": 0.05, "py": -0.05}]))
    result = run("plan", mission, "--method", "mip", "--chi-file", chis, "--time-limit", "30",
                 "-o", tmp_path / "p.json", "--quiet", "--json")
    assert result.exit_code in (0, 1), result.output
    assert json.loads(result.stdout)["mip"]["examples"] == 2
    # an open-loop design has no gain to take
    result = run("plan", mission, "--method", "mip", "--gain-from", tmp_path / "p.json",
                 "--quiet")
    assert result.exit_code == 2 and "no gain K" in result.output


@pytest.mark.parametrize("args, message", [
    (["specs/turtlebot-loiter.yaml", "--method", "mip"], "needs linear dynamics"),
    (["MISSION", "--method", "cg", "--gain-from", "x.json"], "options of --method mip"),
    (["MISSION", "--method", "mip", "--facets", "2"], "mip_facets (--facets) must be at least 4"),
    (["MISSION", "--method", "mip", "--time-limit", "0"],
     "mip_time_limit (--time-limit) must be a positive number of seconds"),
])
def test_bad_mip_input_is_exit_2(mission, args, message):
    args = [str(mission) if a == "MISSION" else a for a in args]
    result = run("plan", *args, "--quiet")
    assert result.exit_code == 2, result.output
    assert message in result.output


def test_non_linear_predicate_is_located(tmp_path):
    path = tmp_path / "sin.yaml"
    path.write_text(REACH_AVOID.replace('spec: "F (goal <= 0.5)', 'spec: "F (sin(px) <= 0.5)'))
    result = run("plan", path, "--method", "mip", "--quiet")
    assert result.exit_code == 2, result.output
    assert "sin() of a signal" in result.output and "^" in result.output


def test_bench_runs_mip_with_its_time_limit(mission, tmp_path):
    result = run("bench", mission, "--methods", "mip", "--seeds", "0", "--mip-time-limit", "20",
                 "-o", tmp_path, "--quiet")
    assert result.exit_code == 0, result.output
    row = json.loads((tmp_path / "results.jsonl").read_text().splitlines()[0])
    assert row["method"] == "mip" and row["mip_status"] == "optimal"
    assert row["mip_time_limit"] == 20 and row["mip_binary"] > 0
    assert row["mip_rho"] >= row["mip_claimed_rho"] - 1e-6
    assert "satisfy their examples" in (tmp_path / "summary.md").read_text()
    bad = run("bench", mission, "--methods", "mip", "--mip-time-limit", "1",
              "--mip-time-limit", "2", "-o", tmp_path, "--quiet")
    assert bad.exit_code == 2
