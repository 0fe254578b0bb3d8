"""Time units in interval bounds (``F[0, 500ms]``): values in seconds, located unit errors."""

from __future__ import annotations

import math

import pytest

from stlcg_cli import SpecError, format_formula, parse_formula
from stlcg_cli.stl import ast as A  # noqa: N812

SECONDS = {"ms": 0.001, "s": 1.0, "min": 60.0, "h": 3600.0}


@pytest.mark.parametrize("unit", sorted(SECONDS))
@pytest.mark.parametrize("space", ["", " "])
@pytest.mark.parametrize("value", ["0", "1", "2.5", "500", ".25", "1e2"])
def test_a_bound_with_a_unit_is_that_many_seconds(unit, space, value):
    phi = parse_formula(f"F[0, {value}{space}{unit}] x > 0")
    expected = float(value) / 1000 if unit == "ms" else float(value) * SECONDS[unit]
    assert phi.interval.hi == expected
    # the printed seconds read back to the same formula
    assert parse_formula(format_formula(phi)) == phi


def test_milliseconds_are_exact_decimal_seconds():
    # 100 ms is the float nearest 0.1, not 100 * 0.001 (which is 0.10000000000000001)
    assert parse_formula("F[0, 100ms] x > 0").interval.hi == 0.1
    assert parse_formula("F[300ms, 700ms] x > 0").interval == A.Interval(0.3, 0.7)


@pytest.mark.parametrize(
    ("text", "lo", "hi"),
    [
        ("F[0, 500ms] x > 0", 0.0, 0.5),
        ("G[1.5s, 2min] x > 0", 1.5, 120.0),
        ("x > 0 U[0, 10 s] y > 0", 0.0, 10.0),
        ("x > 0 R[1 min, 1h] y > 0", 60.0, 3600.0),
        ("x > 0 S[250ms, 2] y > 0", 0.25, 2.0),
        ("O[1, 2s] x > 0", 1.0, 2.0),  # bare numbers are seconds and mix with units
        ("H[0ms, inf] x > 0", 0.0, math.inf),
        ("F[0, inf] x > 0", 0.0, math.inf),
    ],
)
def test_units_on_every_temporal_operator(text, lo, hi):
    phi = parse_formula(text)
    assert (phi.interval.lo, phi.interval.hi) == (lo, hi)


def test_bare_bounds_and_following_signals_are_unaffected():
    assert parse_formula("F[0, 5] x > 0") == A.Eventually(
        A.Interval(0.0, 5.0), A.Predicate(A.Name("x"), ">", A.Number(0.0))
    )
    # a signal called like a unit after the interval is a signal
    assert parse_formula("F[0, 5] s > 0").operand.left == A.Name("s")
    assert parse_formula("G[0, 1] (ms >= h)").operand.right == A.Name("h")


def test_units_make_an_interval_empty_by_their_value():
    with pytest.raises(SpecError, match=r"empty interval \[120, 1\]"):
        parse_formula("F[2min, 1] x > 0")


@pytest.mark.parametrize(
    ("text", "column", "fragment"),
    [
        ("F[0, 3 sec] x > 0", 8, "unknown time unit 'sec' (did you mean 's'?)"),
        ("F[0, 3sec] x > 0", 7, "unknown time unit 'sec' (did you mean 's'?)"),
        ("F[0, 3 hours] x > 0", 8, "(did you mean 'h'?)"),
        ("F[0, 3 m] x > 0", 8, "(did you mean 'min'?)"),
        ("F[0, 3 msec] x > 0", 8, "(did you mean 'ms'?)"),
        ("F[0, 3 mn] x > 0", 8, "(did you mean 'min'?)"),
        ("F[0, 3 parsecs] x > 0", 8, "unknown time unit 'parsecs'"),
        ("F[0, -3ms] x > 0", 6, "must be >= 0, got -3ms"),
        ("F[1, 2 x > 0", 8, "unexpected 'x'; expected ',', ']' or a time unit"),
    ],
)
def test_unit_errors_are_located(text, column, fragment):
    with pytest.raises(SpecError) as info:
        parse_formula(text)
    assert (info.value.line, info.value.column) == (1, column), str(info.value)
    assert fragment in info.value.message


def test_unknown_unit_lists_the_known_ones():
    with pytest.raises(SpecError, match="ms, s, min or h"):
        parse_formula("F[0, 3 fortnights] x > 0")


def test_units_are_checked_against_dt_in_seconds():
    from stlcg_cli.stl.analysis import interval_steps

    phi = parse_formula("F[200ms, 1.5 s] x > 0")
    steps = interval_steps(phi.interval, 0.1)
    assert (steps.lo, steps.hi) == (2, 15)
    with pytest.raises(SpecError, match="not a multiple"):
        interval_steps(parse_formula("F[0, 250ms] x > 0").interval, 0.1)
