"""`stlplan plan`, `falsify` and `verify`: exit codes, plan files, bad input, interruption."""

from __future__ import annotations

import json

import pytest

from tests.helpers import SMALL
from tests.helpers import run_cli as run


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    return tmp_path_factory.mktemp("plans")


@pytest.fixture(scope="module")
def mission(workdir):
    path = workdir / "small.yaml"
    path.write_text(SMALL)
    return path


@pytest.fixture(scope="module")
def robust_plan(workdir, mission):
    out = workdir / "robust.json"
    result = run("plan", mission, "-o", out, "--seed", "0", "--quiet", "--json")
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["status"] == "robust"
    assert summary["worst_case"]["rho_exact"] > 0
    return out


@pytest.fixture(scope="module")
def fragile_plan(workdir, mission):
    out = workdir / "fragile.json"
    result = run("plan", mission, "-o", out, "--method", "nominal", "--quiet")
    assert result.exit_code == 1, result.output  # the adversary found a counterexample
    assert "not-robust" in result.stdout
    return out


def test_plan_file_contents(robust_plan):
    doc = json.loads(robust_plan.read_text())
    assert doc["schema_version"] == 1
    assert doc["tool"]["name"] == "stlplan"
    assert doc["method"] == "cg" and doc["seed"] == 0
    assert doc["settings"]["objective"] == "soft-worst"
    assert len(doc["mission"]["sha256"]) == 64 and "single-integrator" in doc["mission"]["text"]
    assert set(doc["theta"]) == {"u"} and len(doc["theta"]["u"]) == 8
    ex = doc["examples"]
    assert ex["names"] == ["px", "py"]
    assert len(ex["values"]) == len(ex["counterexample"]) >= 4
    assert doc["history"] and {"objective", "worst_chi", "worst_rho_exact", "worst_rho_smooth",
                                "seconds"} <= set(doc["history"][0])
    assert set(doc["timings"]) == {"compile_s", "optimise_s", "total_s"}
    assert "NaN" not in robust_plan.read_text() and "Infinity" not in robust_plan.read_text()


def test_falsify_and_verify_pass_a_robust_plan(robust_plan, workdir):
    report = workdir / "report.json"
    result = run("falsify", robust_plan, "--budget", "128", "--seed", "7", "-o", report)
    assert result.exit_code == 0, result.output
    data = json.loads(report.read_text())
    assert data["rho_exact"] > 0 and data["satisfied"] is True
    assert set(data["worst_chi"]) == {"px", "py"}
    result = run("verify", robust_plan, "--samples", "300", "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data["satisfied"] is True and data["samples"]["fraction_satisfied"] == 1.0
    assert data["samples"]["min"] >= json.loads(robust_plan.read_text())["worst_case"][
        "rho_exact"] - 1e-9


def test_falsify_and_verify_fail_a_fragile_plan(fragile_plan):
    result = run("falsify", fragile_plan, "--json")
    assert result.exit_code == 1
    assert json.loads(result.stdout)["rho_exact"] < 0
    result = run("verify", fragile_plan, "--samples", "500")
    assert result.exit_code == 1
    assert "random chi" in result.stdout
    # the nominal start alone is fine: verify at nominal only passes
    assert run("verify", fragile_plan, "--samples", "0").exit_code == 0
    # and a corner given explicitly is not
    assert run("verify", fragile_plan, "--samples", "0", "--chi", "px=0.2", "--chi",
               "py=0.2").exit_code == 1


def test_simulate_replays_a_plan(robust_plan):
    result = run("simulate", robust_plan, "--json")
    assert result.exit_code == 0
    assert json.loads(result.stdout)["runs"][0]["satisfied"] is True


@pytest.mark.parametrize(
    ("mutate", "fragment"),
    [
        (lambda t: t[: len(t) // 2], "truncated JSON"),
        (lambda t: "[1, 2]", "not a stlplan plan file"),
        (lambda t: t.replace('"schema_version": 1', '"schema_version": 99'), "version"),
        (lambda t: t.replace("single-integrator", "single-integrator "), "sha256"),
        (lambda t: json.dumps({**json.loads(t), "theta": {"u": [[0.0, 0.0]]}}), "shape"),
        (lambda t: json.dumps({**json.loads(t), "theta": {"K": []}}), "exactly u"),
    ],
)
def test_corrupted_plan_files_exit_2(robust_plan, tmp_path, mutate, fragment):
    bad = tmp_path / "bad.json"
    bad.write_text(mutate(robust_plan.read_text()))
    for command in ("falsify", "verify", "simulate"):
        result = run(command, bad)
        assert result.exit_code == 2, (command, result.output)
        assert fragment in result.stderr


def test_verify_bad_chi_exits_2(robust_plan):
    assert "did you mean" in run("verify", robust_plan, "--chi", "pxx=0").stderr
    result = run("verify", robust_plan, "--chi", "px=1.0")
    assert result.exit_code == 2 and "outside its box" in result.stderr
    assert run("verify", robust_plan, "--chi", "px=1.0", "--allow-outside",
               "--samples", "0").exit_code == 1


def test_plan_bad_input_exits_2(mission, tmp_path):
    assert run("plan", tmp_path / "missing.yaml").exit_code == 2
    result = run("plan", mission, "--max-rounds", "0", "-o", tmp_path / "p.json")
    assert result.exit_code == 2 and "at least 1" in result.stderr
    assert not (tmp_path / "p.json").exists()


def test_interrupted_plan_leaves_no_file(mission, tmp_path, monkeypatch):
    import stlcg_cli.planning as planner

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(planner, "plan", interrupted)
    out = tmp_path / "never.json"
    result = run("plan", mission, "-o", out)
    assert result.exit_code == 130
    assert "interrupted" in result.stderr
    assert not out.exists() and not list(tmp_path.glob(".never.json*"))


def test_atomic_write_keeps_the_old_file_on_failure(tmp_path, monkeypatch):
    import os

    from stlcg_cli.io import write_atomic

    target = tmp_path / "plan.json"
    write_atomic(target, "old")

    def broken_replace(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OSError):
        write_atomic(target, "new")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["plan.json"]


def test_plan_file_matches_its_json_schema(robust_plan, fragile_plan):
    from importlib import resources

    import jsonschema

    schema = json.loads(
        resources.files("stlcg_cli").joinpath("schemas/plan.schema.json").read_text()
    )
    jsonschema.Draft202012Validator.check_schema(schema)
    for path in (robust_plan, fragile_plan):
        jsonschema.validate(json.loads(path.read_text()), schema)
    broken = {**json.loads(robust_plan.read_text()), "status": "great"}
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(broken, schema)
