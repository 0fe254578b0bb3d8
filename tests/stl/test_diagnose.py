"""A NaN robustness is traced to the sub-formula and step where it arose, and is exit 3."""

from __future__ import annotations

import inspect

import numpy as np
import pytest
from typer.testing import CliRunner

from stlcg_cli.cli.app import app
from stlcg_cli.stl import ast
from stlcg_cli.stl.diagnose import find_nan, nan_error
from stlcg_cli.stl.parser import parse_expression, parse_formula


def _table(**columns):
    names = list(columns)
    return np.stack([np.asarray(columns[n], float) for n in names], axis=1), names


def test_log_of_a_negative_signal_is_found_at_its_first_step():
    x = [1.0, 2.0, -1.0, -2.0, 3.0]
    table, names = _table(x=x, y=[1.0] * 5)
    formula = parse_formula("y > 0 and F[0, 1] (log(x) + 1 > 0)")
    found = find_nan(formula, table, names, 0.5)
    assert found is not None
    assert found.node == parse_expression("log(x)")
    assert (found.step, found.time) == (2, 1.0)
    assert "log(x)" in found.describe() and "step 2" in found.describe()


def test_an_overflow_to_inf_minus_inf_is_found_at_the_subtraction():
    table, names = _table(a=[1.0, 1e308], b=[1.0, 1e308])
    formula = parse_formula("G (a * 10 - b * 10 > 0)")
    found = find_nan(formula, table, names, 1.0)
    assert isinstance(found.node, ast.BinaryOp) and found.node.op == "-"
    assert found.step == 1


def test_a_nan_signal_inside_a_derived_signal_is_traced_into_its_definition():
    table, names = _table(px=[1.0, 0.25, 2.0], d=[1.0, np.nan, 1.0])
    found = find_nan(parse_formula("G (d > 0)"), table, names, 0.1,
                     definitions={"d": parse_expression("sqrt(px - 0.5)")})
    assert found.signal == "d" and found.node == parse_expression("sqrt(px - 0.5)")
    assert found.step == 1


def test_no_nan_means_no_source():
    table, names = _table(x=[1.0, -1.0])
    assert find_nan(parse_formula("G x > 0"), table, names, 1.0) is None


def test_the_error_carries_the_spec_location():
    text = "y > 0 and\n  G (log(x) > 0)"
    table, names = _table(x=[-1.0], y=[1.0])
    err = nan_error(parse_formula(text), table, names, 1.0, text=text, source="s.stl")
    assert str(err).startswith("s.stl:2:")
    assert "NaN" in str(err) and "log(x)" in str(err)


def _runner() -> CliRunner:
    if "mix_stderr" in inspect.signature(CliRunner.__init__).parameters:
        return CliRunner(mix_stderr=False)
    return CliRunner()


@pytest.mark.parametrize("extra", [[], ["--smoothing", "10"], ["--json"]])
def test_eval_of_a_nan_robustness_is_exit_3_not_violated(tmp_path, extra):
    trace = tmp_path / "t.csv"
    trace.write_text("t,x\n0,1\n0.5,-1\n1.0,1\n")
    result = _runner().invoke(app, ["eval", "G (log(x) > -5)", "--trace", str(trace), *extra])
    assert result.exit_code == 3, (result.stdout, result.stderr)
    assert "log(x)" in result.stderr and "step 1" in result.stderr
    assert "violated" not in result.stdout and "Traceback" not in result.stderr
