"""`stlplan certify` and `stlplan verify --certify`: verdicts, exit codes, reports, bad input."""

from __future__ import annotations

import json

import pytest

from stlcg_cli.judging import mission_digest
from tests.helpers import CERTIFY_MISSION as MISSION
from tests.helpers import run_cli as run

# A kinematic point starting within 0.1 of the origin must reach, and stay within, 0.5 of
# (1, 0). The plan decides the velocity; the margin is 0.5 - 0.1 sqrt(2) = 0.36 if it goes there.

# rho = |px - 0.2| + (a constant): zero at px = 0.2, so a budget of a few boxes cannot decide.
TOUCH = """
name: touch
dynamics: {model: single-integrator}
time: {horizon: 0.5, dt: 0.25}
spec: "(px >= 0.2) or (px <= 0.2)"
design:
  kind: open-loop
  input_bounds: {vx: [-1, 1], vy: [-1, 1]}
exogenous:
  initial_state: {px: [-0.3, 0.8], py: [-0.1, 0.1]}
"""


def write_plan(path, mission: str, u) -> None:
    """A minimal plan file: the embedded mission and theta."""
    path.write_text(json.dumps({
        "schema_version": 1,
        "mission": {"name": "m", "source": None, "sha256": mission_digest(mission),
                    "text": mission},
        "theta": {"u": u},
    }))


@pytest.fixture(scope="module")
def plans(tmp_path_factory):
    folder = tmp_path_factory.mktemp("certify")
    out = {}
    write_plan(folder / "good.json", MISSION, [[1.0, 0.0]] * 4)
    write_plan(folder / "bad.json", MISSION, [[0.0, 0.0]] * 4)
    write_plan(folder / "touch.json", TOUCH, [[0.0, 0.0]] * 2)
    for name in ("good", "bad", "touch"):
        out[name] = folder / f"{name}.json"
    out["folder"] = folder
    return out


def test_certified_plan_exits_0_with_a_full_report(plans):
    report = plans["folder"] / "report.json"
    result = run("certify", plans["good"], "--json", "-o", report)
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert doc == json.loads(report.read_text())
    assert doc["verdict"] == "certified" and doc["lower"] > 0
    assert doc["lower"] <= doc["upper"] and doc["gap"] == pytest.approx(
        doc["upper"] - doc["lower"])
    assert doc["method"] == "affine" and doc["boxes"] >= 1 and doc["seconds"] > 0
    assert set(doc["worst_box"]) == {"px", "py"} and doc["counterexample"] is None
    assert doc["limiting"]["formula"] == "arrive" and doc["limiting"]["predicate"] == "d <= 0.5"
    assert 0 <= doc["limiting"]["time"] <= 1.0
    assert set(doc["formulas_lower"]) == {"arrive"}
    assert doc["settings"] == {"max_boxes": 20000, "tolerance": 0.0, "time_limit": 60.0,
                               "seed": 0}
    human = run("certify", plans["good"])
    assert human.exit_code == 0 and "CERTIFIED" in human.stdout
    assert "limited by 'd <= 0.5' in 'arrive'" in human.stdout


def test_violated_plan_exits_1_with_a_counterexample(plans):
    result = run("certify", plans["bad"], "--json")
    assert result.exit_code == 1, result.output
    doc = json.loads(result.stdout)
    assert doc["verdict"] == "violated" and doc["upper"] < 0
    assert set(doc["counterexample"]) == {"px", "py"}
    assert "counterexample" in run("certify", plans["bad"]).stdout


def test_out_of_budget_exits_4(plans):
    result = run("certify", plans["touch"], "--max-boxes", "5", "--json")
    assert result.exit_code == 4, result.output
    doc = json.loads(result.stdout)
    assert doc["verdict"] == "inconclusive" and doc["stop"] == "max-boxes"
    assert doc["boxes"] <= 5 and doc["lower"] <= 0 <= doc["upper"]


def test_verify_certify_combines_samples_and_proof(plans):
    result = run("verify", plans["good"], "--samples", "50", "--certify", "--json")
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert doc["certify"]["verdict"] == "certified" and doc["satisfied"] is True
    result = run("verify", plans["touch"], "--samples", "20", "--certify", "--max-boxes", "5")
    assert result.exit_code == 4, result.output
    assert "certify: INCONCLUSIVE" in result.stdout


@pytest.mark.parametrize("args", [
    ("--max-boxes", "0"), ("--tolerance", "-1"), ("--time-limit", "0"),
])
def test_bad_budgets_exit_2(plans, args):
    result = run("certify", plans["good"], *args)
    assert result.exit_code == 2 and "error:" in result.output


def test_bad_plan_files_exit_2(plans, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(plans["good"].read_text()[:40])
    result = run("certify", bad)
    assert result.exit_code == 2 and "truncated JSON" in result.output
    assert run("certify", tmp_path / "missing.json").exit_code == 2


def test_help_lists_exit_code_4():
    assert "4 certification inconclusive" in " ".join(run("--help").stdout.split())
