"""`stlplan eval SPEC --trace FILE`: verdict exit codes, output formats and bad input."""

from __future__ import annotations

import json
import math

import pytest

from tests.helpers import invoke_eval as invoke

# x rises 1, 2, 3; y falls 2, 1, 0; sampled every 0.5 s
GOOD = "t,x,y\n0,1,2\n0.5,2,1\n1.0,3,0\n"


@pytest.fixture(autouse=True)
def _no_compilation_cache(monkeypatch, tmp_path):
    # keep the persistent XLA cache out of the user's home during tests
    monkeypatch.setenv("STLPLAN_CACHE_DIR", str(tmp_path / "jax-cache"))
    monkeypatch.setenv("STLPLAN_NO_CACHE", "1")
    monkeypatch.delenv("STLPLAN_DEBUG", raising=False)


@pytest.fixture
def trace(tmp_path):
    def make(text: str = GOOD, name: str = "trace.csv") -> str:
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        return str(path)

    return make


# ----------------------------------------------------------------------------- verdicts


def test_satisfied_exits_0(trace):
    result = invoke("F x > 2.5", "--trace", trace())
    assert result.exit_code == 0
    lines = result.stdout.splitlines()
    assert lines[0] == "0.5  (satisfied)"
    assert lines[1].split() == ["-1.5", "x", ">", "2.5"]
    assert result.stderr == ""


def test_violated_exits_1(trace):
    result = invoke("G x > 1.5", "--trace", trace())
    assert result.exit_code == 1
    assert result.stdout.splitlines()[0] == "-0.5  (violated)"


def test_zero_robustness_is_not_satisfied(trace):
    assert invoke("x > 1", "--trace", trace()).exit_code == 1


@pytest.mark.parametrize(
    ("spec", "rho"),
    [
        ("x > 0", 1.0),
        ("G x > 0", 1.0),
        ("F[0, 0.5] x > 2.5", -0.5),
        ("x > 0 and y > 1.5", 0.5),
        ("x > 5 or y > 1.5", 0.5),
        ("not x > 1.5", 0.5),
        ("F y < 0.5", 0.5),
        ("x < 3.5 U y < 0.5", 0.5),
        ("O[0, 1] x > 0.5", 0.5),
    ],
)
def test_robustness_values(trace, spec, rho):
    result = invoke(spec, "--trace", trace(), "--json")
    assert result.exit_code == (0 if rho > 0 else 1)
    data = json.loads(result.stdout)
    assert data["robustness"] == pytest.approx(rho)


# ----------------------------------------------------------------------------- output


def test_json_fields(trace):
    result = invoke("x > 0 and G y > 1.5", "--trace", trace(), "--json")
    assert result.exit_code == 1
    data = json.loads(result.stdout)
    assert data["formula"] == "x > 0 and G y > 1.5"
    assert data["semantics"] == "exact"
    assert data["smoothing"] is None
    assert data["dt"] == pytest.approx(0.5)
    assert data["n_samples"] == 3
    assert data["robustness"] == pytest.approx(-1.5)
    assert data["satisfied"] is False
    subs = data["subformulas"]
    assert [s["formula"] for s in subs] == ["x > 0", "G y > 1.5"]
    assert [s["robustness"] for s in subs] == [pytest.approx(1.0), pytest.approx(-1.5)]
    assert [s["satisfied"] for s in subs] == [True, False]
    assert "trace" not in data


def test_json_infinite_robustness_is_null_with_note(trace):
    result = invoke("true", "--trace", trace(), "--json")
    assert result.exit_code == 0
    data = json.loads(result.stdout)
    assert data["robustness"] is None
    assert data["satisfied"] is True
    assert "+inf" in data["note"]
    assert data["subformulas"] == []


def test_at_all_prints_a_csv_of_robustness(trace):
    result = invoke("G x > 0", "--trace", trace(), "--at", "all")
    assert result.exit_code == 0
    assert result.stdout.splitlines() == ["t,robustness", "0,1", "0.5,2", "1,3"]


def test_at_all_past_operator(trace):
    result = invoke("O[0, 0.5] x > 2.5", "--trace", trace(), "--at", "all")
    assert result.exit_code == 1
    assert result.stdout.splitlines() == ["t,robustness", "0,-1.5", "0.5,-0.5", "1,0.5"]


def test_at_all_json_has_trace_and_time(trace):
    result = invoke("G x > 2.5", "--trace", trace(), "--at", "all", "--json")
    assert result.exit_code == 1
    data = json.loads(result.stdout)
    assert data["trace"] == [pytest.approx(-1.5), pytest.approx(-0.5), pytest.approx(0.5)]
    assert data["time"] == [0.0, 0.5, 1.0]
    assert data["robustness"] == pytest.approx(-1.5)


@pytest.mark.parametrize("flag", ["--smoothing", "-k"])
def test_smoothing(trace, flag):
    result = invoke("F x > 2.5", "--trace", trace(), flag, "10", "--json")
    assert result.exit_code == 0
    data = json.loads(result.stdout)
    assert data["semantics"] == "smooth"
    assert data["smoothing"] == 10.0
    exact = 0.5
    # a soft max over three samples over-approximates the max by at most log(3) / k
    assert exact <= data["robustness"] <= exact + math.log(3) / 10 + 1e-9
    assert data["robustness"] == pytest.approx(
        math.log(sum(math.exp(10 * v) for v in (-1.5, -0.5, 0.5))) / 10
    )


def test_spec_from_file(trace, tmp_path):
    spec = tmp_path / "spec.stl"
    spec.write_text("# goal\nF[0, 1] x > 2.5\n", encoding="utf-8")
    result = invoke(f"@{spec}", "--trace", trace())
    assert result.exit_code == 0


def test_no_time_column_with_dt(trace):
    result = invoke("F[0, 2] x > 2.5", "--trace", trace("x\n1\n2\n3\n"), "--dt", "1", "--json")
    assert result.exit_code == 0
    data = json.loads(result.stdout)
    assert data["dt"] == 1.0
    assert data["robustness"] == pytest.approx(0.5)


def test_dt_agreeing_with_time_column(trace):
    assert invoke("F x > 2.5", "--trace", trace(), "--dt", "0.5").exit_code == 0


# ----------------------------------------------------------------------------- bad input


def bad(result, *fragments: str) -> None:
    assert result.exit_code == 2, (result.stdout, result.stderr)
    assert result.stdout == ""
    assert result.stderr.startswith("error: ")
    for fragment in fragments:
        assert fragment in result.stderr, result.stderr


def test_missing_column_suggests_a_name(trace):
    path = trace()
    bad(
        invoke("F xx > 2.5", "--trace", path),
        "reads signal 'xx'",
        "no such column",
        "(did you mean 'x'?)",
        "its columns: t, x, y",
    )


def test_nan_cell(trace):
    path = trace("t,x\n0,1\n0.5,nan\n")
    bad(invoke("F x > 0", "--trace", path), f"{path}:3:5:", "holds nan", "    0.5,nan\n        ^")


def test_non_number_cell(trace):
    path = trace("t,x\n0,1\n0.5,fast\n")
    bad(invoke("F x > 0", "--trace", path), f"{path}:3:5:", "'fast' in column 'x' is not a number")


def test_non_uniform_time(trace):
    path = trace("t,x\n0,1\n1,2\n1.5,3\n3,4\n")
    bad(invoke("F x > 0", "--trace", path), f"{path}:4:1:", "not uniformly spaced")


def test_decreasing_time(trace):
    path = trace("t,x\n0,1\n1,2\n0.5,3\n")
    bad(invoke("F x > 0", "--trace", path), f"{path}:4:1:", "must increase")


@pytest.mark.parametrize(("text", "fragment"), [("", "empty"), ("t,x\n", "header but no samples")])
def test_empty_trace(trace, text, fragment):
    bad(invoke("F x > 0", "--trace", trace(text)), fragment)


def test_missing_trace_file(tmp_path):
    bad(invoke("F x > 0", "--trace", str(tmp_path / "none.csv")), "no such trace file")


def test_no_time_column_and_no_dt(trace):
    bad(invoke("F x > 0", "--trace", trace("x\n1\n2\n")), "no t column", "--dt")


def test_dt_conflicting_with_time_column(trace):
    bad(invoke("F x > 0", "--trace", trace(), "--dt", "1"), "--dt 1 disagrees", "dt = 0.5")


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf"])
def test_dt_must_be_positive_and_finite(trace, value):
    bad(invoke("F x > 0", "--trace", trace("x\n1\n2\n"), "--dt", value), "--dt must be a positive")


@pytest.mark.parametrize("value", ["0", "-2", "inf", "nan", "1e31", "1000001"])
def test_smoothing_must_be_in_its_range(trace, value):
    bad(
        invoke("F x > 0", "--trace", trace(), "--smoothing", value),
        "--smoothing must be a number in (0, 1e+06]",
    )


def test_interval_not_a_multiple_of_dt(trace):
    bad(
        invoke("F[0, 0.3] x > 0", "--trace", trace()),
        "1:2:",
        "not a multiple of the sample time dt = 0.5",
        "    F[0, 0.3] x > 0\n     ^",
    )


def test_bad_spec(trace):
    bad(invoke("F x", "--trace", trace()), "1:3: 'x' is not a formula", "    F x\n      ^")


def test_bad_spec_is_reported_before_reading_the_trace(tmp_path):
    bad(invoke("x >", "--trace", str(tmp_path / "none.csv")), "unexpected end of input")


def test_trace_is_required():
    result = invoke("F x > 0")
    assert result.exit_code == 2
    assert "--trace" in result.stderr


# ----------------------------------------------------------------------------- no JAX


def _jax_modules_after(args: list[str], tmp_path) -> tuple[int, str, str]:
    import os
    import subprocess
    import sys
    from pathlib import Path

    code = (
        "import sys\n"
        "from typer.testing import CliRunner\n"
        "from stlcg_cli.cli.app import app\n"
        f"r = CliRunner().invoke(app, {args!r})\n"
        "print(r.exit_code)\n"
        "print(r.stdout.splitlines()[0] if r.stdout else '')\n"
        "print(sorted(m for m in sys.modules if m == 'jax' or m.startswith(('jax.', 'jaxlib'))))\n"
    )
    repo = Path(__file__).resolve().parents[2]
    env = {k: v for k, v in os.environ.items() if k != "STLPLAN_DEBUG"}
    env.update(STLPLAN_NO_CACHE="1", PYTHONPATH=str(repo))
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
        cwd=tmp_path, env=env,
    )
    assert proc.returncode == 0, proc.stderr
    code_line, first, modules = proc.stdout.splitlines()
    return int(code_line), first, modules


@pytest.mark.parametrize(
    "extra", [[], ["--at", "all"], ["--json"], ["--at", "all", "--json"]]
)
def test_exact_eval_does_not_import_jax(trace, tmp_path, extra):
    spec = "(x >= 0) U[0, 0.5] (y <= 1) and O x > 2 and G[0, 1] (F[0, 0.5] y < 0.5)"
    code, first, modules = _jax_modules_after(["eval", spec, "--trace", trace(), *extra],
                                              tmp_path)
    assert code == 1, first
    assert modules == "[]"


def test_smooth_eval_uses_jax(trace, tmp_path):
    code, first, modules = _jax_modules_after(
        ["eval", "F x > 2.5", "--trace", trace(), "--smoothing", "10"], tmp_path
    )
    assert code == 0, first
    assert "'jax'" in modules


def test_exact_eval_parts_match_library(trace):
    """The per-sub-formula lines are the library's robustness of each top-level part."""
    import stlcg_cli as stl
    from stlcg_cli.traces import load_trace_csv

    path = trace()
    spec = "F[0, 0.5] x > 2.5 or (x >= 1.5 U y <= 0.5) or H y > 0.5"
    result = invoke(spec, "--trace", path, "--json")
    data = json.loads(result.stdout)
    signals = load_trace_csv(path).signals
    for part, child in zip(data["subformulas"], stl.parse_formula(spec).operands):
        want = stl.robustness(child, signals, dt=0.5)
        assert part["robustness"] == pytest.approx(want, abs=1e-12)
    assert data["robustness"] == pytest.approx(stl.robustness(spec, signals, dt=0.5))
