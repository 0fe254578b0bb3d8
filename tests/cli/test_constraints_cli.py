"""The CLI on missions with hard constraints and on missions without exogenous parameters."""

from __future__ import annotations

import json

import pytest

from tests.helpers import run_cli as run

# No exogenous block: one chi (of size 0); the arena constraint binds the nominal plan.
NOMINAL = """
name: no-uncertainty
dynamics: {model: single-integrator}
time: {horizon: 2.0, dt: 0.25}
initial_state: {px: 0.0, py: 0.0}
signals: {d: "norm(px - 1, py)"}
spec: "F (G (d <= 0.3))"
design:
  kind: open-loop
  input_bounds: {vx: [-1.5, 1.5], vy: [-1.5, 1.5]}
  init: {u: [0.0, 0.0]}
constraints:
  arena: {expr: px, bounds: [null, 0.95]}
planner: {smoothing: 200, inner_iterations: 300}
"""


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    return tmp_path_factory.mktemp("constraints")


@pytest.fixture(scope="module")
def mission(workdir):
    path = workdir / "nominal.yaml"
    path.write_text(NOMINAL)
    return path


@pytest.fixture(scope="module")
def good_plan(workdir, mission):
    out = workdir / "good.json"
    result = run("plan", mission, "-o", out, "--quiet", "--json")
    assert result.exit_code == 0, result.output
    return out


@pytest.fixture(scope="module")
def bad_plan(workdir, mission):
    # One optimiser step and no global search cannot reach the target: the spec fails (and
    # the file is still written).
    out = workdir / "bad.json"
    result = run("plan", mission, "-o", out, "--quiet", "--inner-iterations", "1",
                 "--max-rounds", "1", "--search", "off")
    assert result.exit_code == 1, result.output
    return out


def test_a_mission_without_exogenous_parameters_plans(good_plan):
    doc = json.loads(good_plan.read_text())
    assert doc["status"] == "robust"
    assert doc["examples"]["names"] == [] and doc["examples"]["values"] == [[]]
    assert len(doc["history"]) == 1
    arena = doc["constraints"]["arena"]
    assert arena["satisfied"] and arena["worst_margin"] >= 0 and arena["chi"] == {}
    assert arena["expr"] == "px" and arena["bounds"] == [None, 0.95]
    # the final px is below the arena's edge
    assert doc["worst_case"]["rho_exact"] > 0.2
    assert set(doc["cost"]) >= {"effort", "state_cost", "input_cost", "terminal_cost", "total"}


def test_falsify_verify_certify_and_simulate_a_plan_without_uncertainty(good_plan):
    result = run("falsify", good_plan, "--json")
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["satisfied"] and report["evaluated"] == 1 and report["worst_chi"] == {}
    assert report["constraints"]["arena"]["satisfied"]
    result = run("verify", good_plan, "--samples", "5", "--json")
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["points"]["nominal"]["constraints"]["arena"] >= 0
    result = run("certify", good_plan, "--json")
    assert result.exit_code == 0, result.output
    cert = json.loads(result.stdout)
    assert cert["verdict"] == "certified" and cert["constraints"]["arena"]["lower"] >= 0
    result = run("simulate", good_plan, "--json")
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["runs"][0]["constraints"]["arena"] >= 0


def test_every_command_reports_a_failing_plan_with_exit_1(bad_plan):
    for command in (("falsify", bad_plan), ("verify", bad_plan, "--samples", "3"),
                    ("certify", bad_plan), ("simulate", bad_plan)):
        result = run(*command)
        assert result.exit_code == 1, (command, result.output)


def test_feasibility_wins_over_the_spec(workdir):
    # The arena edge at 0.5 leaves the target out of reach: the spec on the intervals the
    # constraint allows (px <= 0.5, so d >= 0.5 > 0.3) proves before any planning that no
    # design satisfies it: the plan is reported infeasible (exit 1, as not robust).
    path = workdir / "tight.yaml"
    path.write_text(NOMINAL.replace("bounds: [null, 0.95]", "bounds: [null, 0.5]")
                    .replace("name: no-uncertainty", "name: tight"))
    out = workdir / "tight.json"
    result = run("plan", path, "-o", out, "--quiet")
    assert result.exit_code == 1, result.output
    assert "constraint arena (px)" in result.stdout
    doc = json.loads(out.read_text())
    assert doc["status"] == "infeasible" and doc["worst_case"]["rho_exact"] < 0
    assert doc["upper_bound"]["infeasible"] and doc["upper_bound"]["method"] == "interval"
    assert doc["upper_bound"]["value"] == pytest.approx(0.3 - 0.5)
    assert doc["constraints"]["arena"]["satisfied"]
    result = run("falsify", out, "--json")
    assert result.exit_code == 1
    report = json.loads(result.stdout)
    assert report["constraints_satisfied"] and not report["spec_satisfied"]


def test_a_constraint_violation_alone_fails_the_plan(workdir):
    # The spec always holds; one optimiser step cannot move px below -0.1 by t = 1 s.
    path = workdir / "late.yaml"
    path.write_text(NOMINAL.replace('"F (G (d <= 0.3))"', '"G (d <= 5)"')
                    .replace("arena: {expr: px, bounds: [null, 0.95]}",
                             "arena: {expr: px, bounds: [null, -0.1], window: [1, 2]}"))
    out = workdir / "late.json"
    result = run("plan", path, "-o", out, "--quiet", "--inner-iterations", "1",
                 "--max-rounds", "1", "--search", "off")
    assert result.exit_code == 1, result.output
    doc = json.loads(out.read_text())
    arena = doc["constraints"]["arena"]
    assert doc["worst_case"]["rho_exact"] > 0 and not arena["satisfied"]
    assert arena["worst_margin"] < 0 and arena["time"] >= 1.0
    result = run("falsify", out, "--json")
    assert result.exit_code == 1
    report = json.loads(result.stdout)
    assert report["spec_satisfied"] and not report["satisfied"]
    assert not report["constraints_satisfied"]
    for command in (("verify", out, "--samples", "3"), ("certify", out), ("simulate", out)):
        result = run(*command)
        assert result.exit_code == 1, (command, result.output)
    cert = json.loads(run("certify", out, "--json").stdout)
    assert cert["spec_verdict"] == "certified" and cert["verdict"] == "violated"
    assert cert["constraints"]["arena"]["verdict"] == "violated"


def test_an_infeasible_constraint_is_bad_input(workdir):
    path = workdir / "infeasible.yaml"
    path.write_text(NOMINAL.replace("bounds: [null, 0.95]", "bounds: [0.5, null]"))
    result = run("plan", path, "-o", workdir / "never.json", "--quiet")
    assert result.exit_code == 2
    assert "violated at t = 0 by every admissible start" in result.output
    assert "infeasible.yaml:13:3" in result.output
    assert not (workdir / "never.json").exists()


def test_the_mip_baseline_keeps_hard_constraints(workdir, mission):
    """The constraint px <= 0.95 is a row of the MILP: without it the optimum sits at the
    target's centre px = 1 (robustness 0.3); with it the plan stops at 0.95 (0.25)."""
    out = workdir / "mip.json"
    result = run("plan", mission, "--method", "mip", "-o", out, "--quiet", "--json")
    assert result.exit_code == 0, result.output
    doc = json.loads(out.read_text())
    assert doc["mip"]["claimed_rho"] == pytest.approx(0.25, abs=0.01)
    assert doc["constraints"]["arena"]["worst_margin"] >= -1e-6
    free = workdir / "free.yaml"
    free.write_text(NOMINAL.split("constraints:")[0] + "planner: {smoothing: 200}\n")
    result = run("plan", free, "--method", "mip", "-o", workdir / "free.json", "--quiet")
    assert result.exit_code == 0, result.output
    assert json.loads((workdir / "free.json").read_text())["mip"]["claimed_rho"] == \
        pytest.approx(0.3, abs=0.01)


def test_bench_runs_a_mission_without_uncertainty(mission):
    from stlcg_cli.bench.trials import Trial, run_trial

    row = run_trial(Trial(str(mission), "cg", 0, certify=30.0))
    assert row["success"] is True and row["examples"] == 1 and row["rounds"] == 1
    assert row["judge_margin"] >= 0 and row["certified"] == "certified"


def test_junit_reports_one_case_per_hard_constraint(workdir):
    """falsify, verify and certify --junit: a `constraint NAME` case per hard constraint,
    failing where the constraint fails, placed at its line in the mission file."""
    import xml.etree.ElementTree as ET

    path = workdir / "late-junit.yaml"
    path.write_text(NOMINAL.replace('"F (G (d <= 0.3))"', '"G (d <= 5)"')
                    .replace("arena: {expr: px, bounds: [null, 0.95]}",
                             "arena: {expr: px, bounds: [null, -0.1], window: [1, 2]}"))
    plan_file = workdir / "late-junit.json"
    result = run("plan", path, "-o", plan_file, "--quiet", "--inner-iterations", "1",
                 "--max-rounds", "1", "--search", "off")
    assert result.exit_code == 1, result.output
    line = NOMINAL.splitlines().index("  arena: {expr: px, bounds: [null, 0.95]}") + 1
    for command in (("falsify",), ("verify", "--samples", "3"), ("certify",)):
        report = workdir / f"{command[0]}.xml"
        result = run(*command, plan_file, "--junit", report)
        assert result.exit_code == 1, (command, result.output)
        cases = {c.get("name"): c for c in ET.parse(report).getroot().iter("testcase")}
        case = cases["constraint arena"]
        failure = case.find("failure")
        assert failure is not None, (command, ET.tostring(case))
        message = failure.get("message")
        assert "hard constraint 'arena'" in message and "at chi ;" not in message
        assert message.startswith(f"{path}:{line}:3: "), (command, message)
