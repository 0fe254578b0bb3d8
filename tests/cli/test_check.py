"""`stlplan check`: normalised formula, signals, horizons; exit 2 with a located message."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from stlcg_cli import __version__
from stlcg_cli.cli.app import app
from tests.helpers import cli_runner as _runner
from tests.helpers import invoke

REPO = Path(__file__).resolve().parents[2]


# ----------------------------------------------------------------------------- success


def test_check_prints_formula_signals_and_horizon():
    result = invoke("check", "F[0,5] x > 0 and G y < 1")
    assert result.exit_code == 0
    assert result.stdout.splitlines() == [
        "F[0, 5] x > 0 and G y < 1",
        "signals: x, y",
        "horizon: unbounded into the future, 0 s into the past",
    ]
    assert result.stderr == ""


@pytest.mark.parametrize(
    ("spec", "normalised", "signals", "horizon"),
    [
        (
            "eventually[0,5] always[0,2] speed<=3",
            "F[0, 5] G[0, 2] speed <= 3",
            "speed",
            "7 s into the future, 0 s into the past",
        ),
        (
            "H[0, 3] x > 0 S[0,1] y > 0",
            "H[0, 3] x > 0 S[0, 1] y > 0",
            "x, y",
            "0 s into the future, 4 s into the past",
        ),
        (
            "x > 0 -> (y > 0 U[0, 2.5] z > 0)",
            "x > 0 implies y > 0 U[0, 2.5] z > 0",
            "x, y, z",
            "2.5 s into the future, 0 s into the past",
        ),
        ("O x > 0", "O x > 0", "x", "0 s into the future, unbounded into the past"),
        ("true", "true", "(none)", "0 s into the future, 0 s into the past"),
        (
            "norm(px - 1, py) < 0.5 && !(v>2)",
            "norm(px - 1, py) < 0.5 and not v > 2",
            "px, py, v",
            "0 s into the future, 0 s into the past",
        ),
    ],
)
def test_check_output(spec, normalised, signals, horizon):
    result = invoke("check", spec)
    assert result.exit_code == 0
    assert result.stdout.splitlines() == [normalised, f"signals: {signals}", f"horizon: {horizon}"]


def test_check_json():
    result = invoke("check", "--json", "F[0, 5] x > 0 and O[0, 2] y < 1")
    assert result.exit_code == 0
    data = json.loads(result.stdout)
    assert data == {
        "formula": "F[0, 5] x > 0 and O[0, 2] y < 1",
        "signals": ["x", "y"],
        "future_horizon": 5.0,
        "future_horizon_unbounded": False,
        "past_horizon": 2.0,
        "past_horizon_unbounded": False,
    }


def test_check_json_unbounded_horizon_is_null():
    data = json.loads(invoke("check", "G x > 0", "--json").stdout)
    assert data["future_horizon"] is None
    assert data["future_horizon_unbounded"] is True
    assert data["past_horizon"] == 0.0
    assert data["past_horizon_unbounded"] is False


def test_check_spec_from_file(tmp_path):
    spec = tmp_path / "reach.stl"
    spec.write_text("# reach, then stay\nF[0, 10] (x > 1\n  and G[0, 2] x > 1)\n", encoding="utf-8")
    result = invoke("check", f"@{spec}")
    assert result.exit_code == 0
    assert result.stdout.splitlines()[0] == "F[0, 10] (x > 1 and G[0, 2] x > 1)"
    assert "horizon: 12 s into the future" in result.stdout


def test_check_version_and_help():
    result = invoke("--version")
    assert result.exit_code == 0
    assert result.stdout.strip() == f"stlplan {__version__}"
    result = invoke("--help")
    assert result.exit_code == 0
    assert "check" in result.stdout and "eval" in result.stdout


# ----------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    ("spec", "head", "source_line", "caret"),
    [
        ("F x", "error: 1:3: 'x' is not a formula", "    F x", "      ^"),
        ("x > 0 and", "error: 1:10: unexpected end of input", "    x > 0 and", "             ^"),
        ("F[5, 2] x > 0", "error: 1:2: empty interval [5, 2]", "    F[5, 2] x > 0", "     ^"),
        (
            "nrom(x) > 0",
            "error: 1:1: unknown function 'nrom' (did you mean 'norm'?)",
            "    nrom(x) > 0",
            "    ^",
        ),
        ("x > 0 and\n  y @ 2", "error: 2:5: unexpected character '@'", "      y @ 2", "        ^"),
    ],
)
def test_check_bad_spec_exits_2_with_located_message(spec, head, source_line, caret):
    result = invoke("check", spec)
    assert result.exit_code == 2
    assert result.stdout == ""
    lines = result.stderr.splitlines()
    assert lines[0].startswith(head)
    assert lines[1:3] == [source_line, caret]


def test_check_bad_spec_file_names_the_file(tmp_path):
    spec = tmp_path / "bad.stl"
    spec.write_text("x > 0 and\n  F[3, 1] y > 0\n", encoding="utf-8")
    result = invoke("check", f"@{spec}")
    assert result.exit_code == 2
    assert result.stderr.startswith(f"error: {spec}:2:4: empty interval [3, 1]")
    assert "      F[3, 1] y > 0\n       ^" in result.stderr


def test_check_missing_spec_file(tmp_path):
    result = invoke("check", f"@{tmp_path / 'nope.stl'}")
    assert result.exit_code == 2
    assert "no such spec file" in result.stderr


@pytest.mark.parametrize("spec", ["", "   ", "# nothing\n"])
def test_check_empty_spec(spec):
    result = invoke("check", spec)
    assert result.exit_code == 2
    assert "empty specification" in result.stderr


def test_check_json_bad_spec_prints_no_json():
    result = invoke("check", "--json", "F x")
    assert result.exit_code == 2
    assert result.stdout == ""
    assert "'x' is not a formula" in result.stderr


def test_debug_env_prints_a_traceback():
    result = _runner(env={"STLPLAN_DEBUG": "1"}).invoke(app, ["check", "F x"])
    assert result.exit_code == 2
    assert "Traceback" in result.stderr
    assert "'x' is not a formula" in result.stderr


# ----------------------------------------------------------------------------- real process


def _stlplan() -> str:
    beside = Path(sys.executable).with_name("stlplan")
    if beside.exists():
        return str(beside)
    found = shutil.which("stlplan")
    assert found is not None, "the stlplan console script is not installed"
    return found


def _env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "STLPLAN_DEBUG"}
    env["STLPLAN_NO_CACHE"] = "1"
    return env


@pytest.mark.parametrize(
    ("args", "first_line"),
    [(["--help"], None), (["check", "F x > 0"], "F x > 0")],
)
def test_console_script_is_fast(tmp_path, args, first_line):
    start = time.perf_counter()
    proc = subprocess.run(
        [_stlplan(), *args], capture_output=True, text=True, timeout=30, cwd=tmp_path, env=_env()
    )
    elapsed = time.perf_counter() - start
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    if first_line is None:
        assert "Usage" in proc.stdout and "check" in proc.stdout
    else:
        assert proc.stdout.splitlines()[0] == first_line
    assert elapsed < 3.0, f"stlplan {' '.join(args)} took {elapsed:.2f} s"


def test_check_does_not_import_jax(tmp_path):
    code = (
        "import sys\n"
        "from typer.testing import CliRunner\n"
        "from stlcg_cli.cli.app import app\n"
        "assert not [m for m in sys.modules if m == 'jax' or m.startswith('jax.')], 'import'\n"
        "r = CliRunner().invoke(app, ['check', '--json', 'F[0, 5] x > 0 and G y < 1'])\n"
        "assert r.exit_code == 0, r.output\n"
        "r = CliRunner().invoke(app, ['check', 'F x'])\n"
        "assert r.exit_code == 2, r.output\n"
        "print(sorted(m for m in sys.modules if m == 'jax' or m.startswith(('jax.', 'jaxlib'))))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=tmp_path,
        env={**_env(), "PYTHONPATH": str(REPO)},
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"


# ----------------------------------------------------------------------------- regions


def test_check_a_mission_with_regions():
    demo = str(REPO / "specs" / "regions-demo.yaml")
    result = invoke("check", demo)
    assert result.exit_code == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0] == f"{demo}: mission 'regions-demo' is valid (model single-integrator)"
    assert lines[2] == (
        "  avoid: G 0.6 - norm(px - 2, py - 1.5) <= 0 and G max(min(px - 0.8, 1.6 - px, "
        "py - 2.2, 3 - py), 0) - norm(max(0.8 - px, px - 1.6, 0), max(2.2 - py, py - 3, 0)) <= 0"
    )
    assert "  signals: px, py" in lines


def test_check_a_region_without_a_mission_is_unknown():
    result = invoke("check", "inside(goal)")
    assert result.exit_code == 2
    assert "1:8: unknown region 'goal'; regions: none are defined" in result.stderr
