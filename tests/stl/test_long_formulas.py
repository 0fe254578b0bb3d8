"""Formulas of 100,000 operators parse in linear time; nesting past the limit is exit 2."""

from __future__ import annotations

import time

import numpy as np
import pytest

from stlcg_cli.errors import SpecError
from stlcg_cli.limits import NESTING_DEPTH
from stlcg_cli.stl import ast
from stlcg_cli.stl.numpy_eval import evaluate
from stlcg_cli.stl.parser import parse_formula
from stlcg_cli.stl.printer import format_formula

X = np.linspace(-1.0, 2.0, 31)


def _chain(n: int, op: str = "and") -> str:
    return f" {op} ".join(f"x > {-(i % 97) / 10}" for i in range(n))


def test_a_100000_operator_conjunction_parses_flat_and_evaluates():
    n = 100_000
    formula = parse_formula(_chain(n))
    assert isinstance(formula, ast.And) and len(formula.operands) == n
    assert all(isinstance(p, ast.Predicate) for p in formula.operands)
    result = evaluate(formula, {"x": X}, 0.1)
    # brute force: the minimum over the conjuncts of x - c at every sample
    offsets = np.array([-(i % 97) / 10 for i in range(n)])
    expected = np.min(X[:, None] - offsets[None, :], axis=1)
    np.testing.assert_allclose(result.trace, expected)


def test_parse_time_grows_linearly():
    # loose: a quadratic step (a new tuple per operator) makes the ratio ~100
    times = {}
    for n in (10_000, 100_000):
        start = time.perf_counter()
        parse_formula(_chain(n, "or"))
        times[n] = time.perf_counter() - start
    assert times[100_000] / times[10_000] < 30, times


def test_grouped_chains_merge_into_one_operator_in_source_order():
    n = 5_000
    right_nested = "".join(f"x > {i} and (" for i in range(n)) + "x > -1" + ")" * n
    formula = parse_formula(right_nested)
    assert isinstance(formula, ast.And) and len(formula.operands) == n + 1
    values = [p.right.value for p in formula.operands]
    assert values == [float(i) for i in range(n)] + [-1.0]
    mixed = parse_formula("(x > 1 and x > 2) and (x > 3 and (x > 4 and x > 5))")
    assert [p.right.value for p in mixed.operands] == [1.0, 2.0, 3.0, 4.0, 5.0]
    assert parse_formula("(a > 0 or b > 0) and c > 0") == parse_formula(
        "c > 0 and (a > 0 or b > 0)").__class__((parse_formula("a > 0 or b > 0"),
                                                parse_formula("c > 0")))


def test_a_10000_conjunct_formula_prints_and_reparses_to_itself():
    formula = parse_formula(_chain(10_000) + " or G[0, 1] (y < 3)")
    assert parse_formula(format_formula(formula)) == formula


def test_nesting_at_the_limit_works_everywhere():
    text = "not " * (NESTING_DEPTH - 1) + "x > 0.5"  # NESTING_DEPTH operators
    formula = parse_formula(text)
    sign = -1.0 if (NESTING_DEPTH - 1) % 2 else 1.0
    np.testing.assert_allclose(evaluate(formula, {"x": X}, 0.1).trace, sign * (X - 0.5))
    assert parse_formula(format_formula(formula)) == formula
    from stlcg_cli.stl.compile import robustness

    assert robustness(formula, {"x": X}, 0.1) == pytest.approx(sign * (X[0] - 0.5))


def test_a_sum_at_the_limit_evaluates_like_numpy():
    terms = NESTING_DEPTH - 1  # the comparison is one more operator
    text = " + ".join(f"x{i % 3}" for i in range(terms)) + " > 0"
    signals = {f"x{j}": X * (j + 1) for j in range(3)}
    got = evaluate(parse_formula(text), signals, 0.1).trace
    expected = np.zeros_like(X)
    for i in range(terms):  # left to right, as written
        expected = expected + signals[f"x{i % 3}"]
    np.testing.assert_array_equal(got, expected)


@pytest.mark.parametrize("text", [
    " + ".join(["x"] * (NESTING_DEPTH + 5)) + " > 0",
    "not " * (NESTING_DEPTH + 1) + "x > 0",
    "F[0, 1] " * 100_000 + "x > 0",
    "-" * 5000 + "x > 0",
])
def test_nesting_past_the_limit_is_a_located_error(text):
    with pytest.raises(SpecError) as info:
        parse_formula(text)
    err = info.value
    assert f"more than {NESTING_DEPTH} operators deep" in err.message
    assert err.line == 1 and err.column is not None


def test_deep_parentheses_alone_are_fine():
    assert parse_formula("(" * 50_000 + "x > 0" + ")" * 50_000) == parse_formula("x > 0")
