"""`stlplan eval`: --resample for non-uniform time stamps, verdicts in --json, '==' warnings."""

from __future__ import annotations

import json

import numpy as np
import pytest

from stlcg_cli.stl.compile import robustness
from stlcg_cli.stl.parser import parse_formula
from tests.helpers import invoke_eval as invoke


@pytest.fixture(autouse=True)
def _no_compilation_cache(monkeypatch, tmp_path):
    monkeypatch.setenv("STLPLAN_CACHE_DIR", str(tmp_path / "jax-cache"))
    monkeypatch.setenv("STLPLAN_NO_CACHE", "1")
    monkeypatch.delenv("STLPLAN_DEBUG", raising=False)


@pytest.fixture
def trace(tmp_path):
    def make(text: str) -> str:
        path = tmp_path / "trace.csv"
        path.write_text(text, encoding="utf-8")
        return str(path)

    return make

# t jumps from 0.2 to 0.5: not uniform
IRREGULAR = "t,x\n0,1\n0.1,2\n0.2,-1\n0.5,3\n0.6,0.5\n"


def test_non_uniform_time_is_refused_by_default_naming_the_row(trace):
    path = trace(IRREGULAR)
    result = invoke("F x > 0", "--trace", path)
    assert result.exit_code == 2
    assert f"{path}:5:1:" in result.stderr and "not uniformly spaced" in result.stderr
    assert "previous" in result.stderr  # the way out is named
    assert invoke("F x > 0", "--trace", path, "--resample", "refuse").exit_code == 2


@pytest.mark.parametrize(
    ("rule", "x"),
    [
        ("previous", [1, 2, -1, -1, -1, 3, 0.5]),  # zero-order hold
        ("linear", [1, 2, -1, 1 / 3, 5 / 3, 3, 0.5]),
    ],
)
def test_resampled_robustness_matches_the_rule(trace, rule, x):
    path = trace(IRREGULAR)
    spec = "G[0, 0.3] (x >= -0.5) or F[0.3, 0.4] (x > 2)"
    result = invoke(spec, "--trace", path, "--resample", rule, "--dt", "0.1", "--json",
                    "--at", "all")
    doc = json.loads(result.stdout)
    want = np.asarray(robustness(parse_formula(spec), {"x": np.array(x, float)}, 0.1, at="all"))
    np.testing.assert_allclose(doc["trace"], want, atol=1e-9)
    assert result.exit_code == (0 if want[0] > 0 else 1)
    assert doc["resampled"] == {"rule": rule, "dt": 0.1, "samples_in": 5, "samples_out": 7}
    assert doc["n_samples"] == 7 and doc["dt"] == 0.1


def test_resampling_defaults_to_the_median_step_and_says_so(trace):
    path = trace(IRREGULAR)
    result = invoke("F x > 2.5", "--trace", path, "--resample", "previous")
    assert result.exit_code == 0
    assert "resampled 5 samples" in result.stderr and "dt = 0.1 s" in result.stderr
    assert "zero-order hold" in result.stderr


def test_resampling_needs_a_time_column(trace):
    result = invoke("F x > 0", "--trace", trace("x\n1\n2\n"), "--resample", "linear",
                    "--dt", "0.1")
    assert result.exit_code == 2 and "no t column" in result.stderr


def test_json_carries_a_verdict_next_to_every_robustness(trace):
    path = trace("t,x,y\n0,1,2\n0.5,2,1\n1.0,3,0\n")
    doc = json.loads(invoke("F x > 2.5 and G y >= 0.5", "--trace", path, "--json", "--at",
                            "all").stdout)
    assert doc["satisfied"] is (doc["robustness"] > 0)
    for sub in doc["subformulas"]:
        assert sub["satisfied"] is (sub["robustness"] > 0)
    assert [s["t"] for s in doc["samples"]] == doc["time"]
    assert [s["robustness"] for s in doc["samples"]] == doc["trace"]
    assert [s["satisfied"] for s in doc["samples"]] == [v > 0 for v in doc["trace"]]


def test_equality_predicates_are_warned_about_on_stderr(trace):
    path = trace("t,x\n0,1\n0.5,2\n")
    result = invoke("F (x == 2)", "--trace", path)
    assert result.exit_code == 1  # robustness 0 at best: not satisfied
    assert result.stdout.startswith("0  (violated)")
    assert result.stderr.startswith("warning: 1:4: 'x == 2' is an exact equality")
    assert "abs(x - 2) <= eps" in result.stderr
    assert invoke("F (x >= 2)", "--trace", path).stderr == ""
