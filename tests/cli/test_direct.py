"""A plain `eval` command line run directly gives exactly what the Typer app gives."""

from __future__ import annotations

import inspect
import os
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from stlcg_cli.cli.app import app
from stlcg_cli.cli.direct import parse_eval_args, run_eval

GOOD = "t,x,y\n0,1,2\n0.5,2,1\n1.0,3,0\n"
REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True)
def _no_caches(monkeypatch, tmp_path):
    monkeypatch.setenv("STLPLAN_CACHE_DIR", str(tmp_path / "jax-cache"))
    monkeypatch.setenv("STLPLAN_NO_CACHE", "1")
    monkeypatch.delenv("STLPLAN_DEBUG", raising=False)


@pytest.fixture
def csv(tmp_path) -> str:
    path = tmp_path / "trace.csv"
    path.write_text(GOOD, encoding="utf-8")
    return str(path)


def _typer(args: list[str]) -> tuple[int, str, str]:
    kwargs = {}
    if "mix_stderr" in inspect.signature(CliRunner.__init__).parameters:
        kwargs["mix_stderr"] = False
    result = CliRunner(**kwargs).invoke(app, args)
    return result.exit_code, result.stdout, result.stderr


def _direct(args: list[str], capsys) -> tuple[int, str, str]:
    parsed = parse_eval_args(args)
    assert parsed is not None, args
    capsys.readouterr()
    code = run_eval(parsed)
    out = capsys.readouterr()
    return code, out.out, out.err


RUNS = [
    ["F x > 2.5"],
    ["G x > 1.5"],
    ["x > 0 and G y > 1.5", "--json"],
    ["G x > 2.5", "--at", "all"],
    ["O[0, 0.5] x > 2.5", "--json", "--at", "all"],
    ["F x > 2.5", "--dt", "0.5"],
    ["F x > 2.5", "--dt", "1"],  # disagrees with the t column: exit 2
    ["F x > 2.5", "--dt", "-1"],
    ["F x > 2.5", "--dt", "nan"],
    ["F x > 2.5", "-k", "10", "--json"],
    ["F x > 2.5", "--smoothing", "0"],
    ["F[0, 0.3] x > 0"],  # interval not a multiple of dt
    ["F x"],  # bad spec
    ["F xx > 2.5"],  # unknown column
    ["true", "--json"],
    ["F x > 2.5", "--resample", "previous"],
    ["F x > 2.5", "--resample", "linear", "--dt", "0.25", "--json"],
]


@pytest.mark.parametrize("args", RUNS, ids=[" ".join(a) for a in RUNS])
def test_direct_run_equals_typer(args, csv, capsys):
    argv = ["eval", args[0], "--trace", csv, *args[1:]]
    assert _direct(argv, capsys) == _typer(argv)


def test_direct_run_missing_trace_file(tmp_path, capsys):
    argv = ["eval", "F x > 0", "--trace", str(tmp_path / "none.csv")]
    assert _direct(argv, capsys) == _typer(argv)


@pytest.mark.parametrize(
    "tail",
    [
        ["--help"],
        ["--trace=PATH"],
        ["--trace", "PATH", "--trace", "PATH"],
        ["--trace", "PATH", "--dt", "abc"],
        ["--trace", "PATH", "--dt", "1_0"],
        ["--trace", "PATH", "--at", "end"],
        ["--trace", "PATH", "--resample", "cubic"],
        ["--trace", "PATH", "--verbose"],
        ["--trace", "PATH", "second spec"],
        ["--trace", "PATH", "--"],
        ["--trace"],
        [],
    ],
)
def test_other_command_lines_go_through_typer(tail):
    assert parse_eval_args(["eval", "F x > 0", *tail]) is None


@pytest.mark.parametrize("argv", [[], ["check", "x > 0"], ["--version"], ["plan", "eval"]])
def test_other_commands_go_through_typer(argv):
    assert parse_eval_args(argv) is None


def test_console_entry_point_exit_codes(csv, tmp_path):
    """python -m stlcg_cli.cli.app (main()) takes the direct route: exit codes and output."""
    def run(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run(
            [sys.executable, "-m", "stlcg_cli.cli.app", *args], capture_output=True,
            text=True, timeout=60, cwd=tmp_path,
            env={**os.environ, "PYTHONPATH": str(REPO), "STLPLAN_NO_CACHE": "1"},
        )

    ok = run("eval", "F x > 2.5", "--trace", csv)
    assert ok.returncode == 0 and ok.stdout.startswith("0.5  (satisfied)"), ok.stderr
    assert run("eval", "G x > 1.5", "--trace", csv).returncode == 1
    bad = run("eval", "F x", "--trace", csv)
    assert bad.returncode == 2 and bad.stderr.startswith("error: ")
    usage = run("eval", "F x > 0", "--trace", csv, "--dt", "abc")
    assert usage.returncode == 2 and "--dt" in usage.stderr
