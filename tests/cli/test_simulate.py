"""`stlplan simulate` and `stlplan models` through the Typer app."""

from __future__ import annotations

import csv
import io
import json

import pytest
from typer.testing import CliRunner

from stlcg_cli.cli.app import app

MISSION = """
name: di-reach
dynamics: {model: double-integrator-2d}
time: {horizon: 2.0, dt: 0.5}
signals: {r: "norm(px - 1, py)"}
formulas:
  reach: "F (r <= 0.6)"
  bounded: "G (abs(px) <= 3)"
spec: "reach and bounded"
design:
  kind: open-loop
  input_bounds: {ux: [-2, 2], uy: [-2, 2]}
  init: {u: [1.0, 0.0]}
exogenous:
  initial_state: {px: [-0.2, 0.2], py: [-0.1, 0.1]}
  disturbance: {wx: 0.1}
"""


@pytest.fixture
def mission(tmp_path):
    path = tmp_path / "m.yaml"
    path.write_text(MISSION)
    return path


def run(*args):
    result = CliRunner().invoke(app, [str(a) for a in args])
    assert "Traceback" not in result.output
    return result


def test_simulate_nominal_summary(mission):
    result = run("simulate", mission)
    assert result.exit_code in (0, 1), result.output
    assert "run 0: robustness" in result.stdout
    assert "reach" in result.stdout and "bounded" in result.stdout


def test_simulate_json_summary_and_exit_code(mission):
    result = run("simulate", mission, "--json", "--chi", "px=0.2")
    data = json.loads(result.stdout)
    (r,) = data["runs"]
    assert r["chi"]["px"] == 0.2
    assert r["chi"]["wx"] == 0.0  # constant over the steps: shown once
    assert set(r["formulas"]) == {"reach", "bounded"}
    assert result.exit_code == (0 if r["satisfied"] else 1)
    assert r["satisfied"] == (r["robustness"] > 0)


def test_simulate_csv_output(mission, tmp_path):
    out = tmp_path / "traj.csv"
    result = run("simulate", mission, "-o", out, "--chi", "py=0.05")
    assert result.exit_code in (0, 1)
    rows = list(csv.reader(io.StringIO(out.read_text())))
    assert rows[0] == ["t", "px", "py", "vx", "vy", "ux", "uy", "r"]
    assert len(rows) == 1 + 5
    assert float(rows[1][2]) == 0.05
    assert [float(r[0]) for r in rows[1:]] == [0.0, 0.5, 1.0, 1.5, 2.0]
    assert not list(tmp_path.glob(".traj.csv.*"))  # the temporary file was renamed away


def test_simulate_chi_file_batch_json(mission, tmp_path):
    chis = tmp_path / "chis.json"
    chis.write_text(json.dumps([{"px": -0.2}, {"px": 0.2, "wx": [0.1, -0.1, 0.1, -0.1]}]))
    out = tmp_path / "runs.json"
    result = run("simulate", mission, "--chi-file", chis, "-o", out)
    assert result.exit_code in (0, 1)
    data = json.loads(out.read_text())
    assert len(data["runs"]) == 2
    assert data["runs"][1]["chi"]["wx"] == [0.1, -0.1, 0.1, -0.1]
    assert data["runs"][0]["states"]["px"][0] == -0.2
    assert len(data["runs"][0]["signals"]["r"]) == 5


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--chi", "pxx=0.1"], "did you mean 'px'"),
        (["--chi", "px=5"], "outside its box"),
        (["--chi", "px"], "NAME=VALUE"),
        (["--chi", "px=abc"], "not a number"),
        (["-o", "out.txt"], ".csv or .json"),
    ],
)
def test_simulate_bad_input_exits_2(mission, args, fragment):
    result = run("simulate", mission, *args)
    assert result.exit_code == 2
    assert fragment in result.stderr


def test_simulate_allow_outside(mission):
    result = run("simulate", mission, "--chi", "px=5", "--allow-outside", "--json")
    assert result.exit_code in (0, 1)
    assert json.loads(result.stdout)["runs"][0]["chi"]["px"] == 5.0


def test_simulate_csv_needs_one_chi(mission, tmp_path):
    chis = tmp_path / "chis.json"
    chis.write_text(json.dumps([{"px": -0.2}, {"px": 0.2}]))
    result = run("simulate", mission, "--chi-file", chis, "-o", tmp_path / "x.csv")
    assert result.exit_code == 2
    assert "write .json instead" in result.stderr


def test_simulate_missing_mission_exits_2(tmp_path):
    result = run("simulate", tmp_path / "nope.yaml")
    assert result.exit_code == 2


def test_models_lists_builtins():
    result = run("models", "--json")
    assert result.exit_code == 0
    ids = {m["id"] for m in json.loads(result.stdout)}
    assert {"cw-satellite", "dubins", "double-integrator-2d", "double-integrator-3d",
            "single-integrator"} <= ids
    text = run("models").stdout
    assert "semi_major_axis" in text and "heading" in text
