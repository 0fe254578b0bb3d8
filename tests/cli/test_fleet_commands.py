"""Every command on a fleet mission: plan (cg and the mixed-integer baseline), verify,
falsify with a JUnit case per named formula, certify over the joint start box, simulate,
plot and check, through the command line."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import pytest

from tests.fleet_missions import fleet_text
from tests.helpers import run_cli as run

FAST = "planner: {adversary_iterations: 20, inner_iterations: 200}\n"


@pytest.fixture(scope="module")
def fleet(tmp_path_factory):
    path = tmp_path_factory.mktemp("fleet") / "fleet.yaml"
    path.write_text(fleet_text(extra=FAST))
    return path


@pytest.fixture(scope="module")
def plan(fleet):
    out = fleet.parent / "fleet.plan.json"
    result = run("plan", fleet, "-o", out, "--json", "--quiet")
    assert result.exit_code == 0, result.output
    return out, json.loads(result.stdout)


def test_plan_is_robust_for_every_agent(plan):
    _out, summary = plan
    assert summary["status"] == "robust"
    worst = summary["worst_case"]
    assert set(worst["chi"]) == {"a1.px", "a1.py", "a2.px", "a2.py"}
    assert worst["rho_exact"] > 0 and set(worst["formulas"]) == {"reach", "apart"}
    assert set(summary["constraints"]) == {"a1.arena", "a2.arena"}


def test_verify_and_certify_over_the_joint_box(plan):
    out, summary = plan
    verified = run("verify", out, "--json")
    assert verified.exit_code == 0, verified.output
    certified = run("certify", out, "--json")
    assert certified.exit_code == 0, certified.output
    report = json.loads(certified.stdout)
    assert report["verdict"] == "certified"
    assert report["lower"] <= summary["worst_case"]["rho_exact"] + 1e-9


def test_falsify_writes_a_case_per_named_formula(plan, tmp_path):
    out, _ = plan
    junit = tmp_path / "fleet.xml"
    result = run("falsify", out, "--junit", junit, "--json")
    assert result.exit_code == 0, result.output
    cases = {c.get("name") for c in ET.parse(junit).getroot().iter("testcase")}
    assert {"reach", "apart", "spec", "constraint a1.arena", "constraint a2.arena"} <= cases


def test_simulate_and_plot_name_every_agent(plan, tmp_path):
    pytest.importorskip("matplotlib")
    out, _ = plan
    csv = tmp_path / "run.csv"
    result = run("simulate", out, "--chi", "a2.px=3.05", "-o", csv)
    assert result.exit_code == 0, result.output
    header = csv.read_text().splitlines()[0].split(",")
    assert {"a1.px", "a2.px", "a1.vx", "a2.vy"} <= set(header)
    png = tmp_path / "fleet.png"
    assert run("plot", out, "-o", png).exit_code == 0 and png.stat().st_size > 0


def test_check_names_the_agents(fleet):
    result = run("check", fleet)
    assert result.exit_code == 0
    assert "agents: a1, a2 (2 x single-integrator)" in result.output


def test_the_mip_baseline_plans_a_fleet_of_linear_agents(fleet, tmp_path):
    pytest.importorskip("highspy")
    out = tmp_path / "mip.plan.json"
    result = run("plan", fleet, "--method", "mip", "--time-limit", "20", "-o", out,
                 "--json", "--quiet")
    assert result.exit_code in (0, 1), result.output
    summary = json.loads(result.stdout)
    assert summary["mip"]["has_solution"] and summary["mip"]["binary"] > 0
    assert summary["mip"]["resimulated_rho"][0] >= summary["mip"]["claimed_rho"] - 1e-6
