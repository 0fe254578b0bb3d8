"""format_formula: normalised keywords, minimal parentheses, and a parse round trip."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from stlcg_cli import SpecError, format_formula, parse_formula
from stlcg_cli.stl import ast as A  # noqa: N812
from stlcg_cli.stl.printer import format_expression, format_interval, format_number

INF = math.inf


def gt(sig: str, v: float = 0.0) -> A.Predicate:
    return A.Predicate(A.Name(sig), ">", A.Number(float(v)))


X, Y, Z = gt("x"), A.Predicate(A.Name("y"), "<", A.Number(1.0)), gt("z", 2.5)


# ----------------------------------------------------------------------------- fixed cases


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        # keywords are normalised
        ("! x > 0", "not x > 0"),
        ("x > 0 && y < 1", "x > 0 and y < 1"),
        ("x > 0 & y < 1", "x > 0 and y < 1"),
        ("x > 0 || y < 1", "x > 0 or y < 1"),
        ("x > 0 | y < 1", "x > 0 or y < 1"),
        ("x > 0 -> y < 1", "x > 0 implies y < 1"),
        ("x > 0 <-> y < 1", "x > 0 iff y < 1"),
        ("eventually[0, 10] x > 0", "F[0, 10] x > 0"),
        ("always x > 0", "G x > 0"),
        ("once[1, 2] x > 0", "O[1, 2] x > 0"),
        ("historically x > 0", "H x > 0"),
        ("x > 0 until[0,5] y < 1", "x > 0 U[0, 5] y < 1"),
        ("x > 0 release y < 1", "x > 0 R y < 1"),
        ("x > 0 since[0, 3] y < 1", "x > 0 S[0, 3] y < 1"),
        ("true and false", "true and false"),
        # intervals: `[a, b]`, shortest numbers, default [0, inf] omitted, inf kept otherwise
        ("F[0,inf] x > 0", "F x > 0"),
        ("G[2.5,inf] x > 0", "G[2.5, inf] x > 0"),
        ("F[1e1, 2.5e1] x > 0", "F[10, 25] x > 0"),
        ("F[.5, 2.] x > 0", "F[0.5, 2] x > 0"),
        ("F[0, 0] x > 0", "F[0, 0] x > 0"),
        # time units are converted: the printer writes seconds
        ("F[0, 500ms] x > 0", "F[0, 0.5] x > 0"),
        ("G[1.5s, 2min] x > 0", "G[1.5, 120] x > 0"),
        ("x > 0 U[0, 10 s] y < 1", "x > 0 U[0, 10] y < 1"),
        ("F[100 ms, 1h] x > 0", "F[0.1, 3600] x > 0"),
        ("F[2, inf] x > 0", "F[2, inf] x > 0"),
        # equality
        ("x==1", "x == 1"),
        ("abs(x - y) == 0 and z > 2.5", "abs(x - y) == 0 and z > 2.5"),
        # only the parentheses precedence needs
        ("((x > 0)) and ((y < 1))", "x > 0 and y < 1"),
        ("F[0,5] x > 0 and G y < 1", "F[0, 5] x > 0 and G y < 1"),
        ("F[0,5] (x > 0 and y < 1)", "F[0, 5] (x > 0 and y < 1)"),
        ("not (x > 0 or y < 1)", "not (x > 0 or y < 1)"),
        ("(x > 0 or y < 1) and z > 2.5", "(x > 0 or y < 1) and z > 2.5"),
        ("x > 0 and y < 1 or z > 2.5", "x > 0 and y < 1 or z > 2.5"),
        ("(x > 0 and y < 1) and z > 2.5", "x > 0 and y < 1 and z > 2.5"),
        ("x > 0 implies y < 1 implies z > 2.5", "x > 0 implies y < 1 implies z > 2.5"),
        ("(x > 0 implies y < 1) implies z > 2.5", "(x > 0 implies y < 1) implies z > 2.5"),
        ("x > 0 iff y < 1 iff z > 2.5", "x > 0 iff y < 1 iff z > 2.5"),
        ("x > 0 iff (y < 1 iff z > 2.5)", "x > 0 iff (y < 1 iff z > 2.5)"),
        ("x > 0 U y < 1 U z > 2.5", "x > 0 U y < 1 U z > 2.5"),
        ("(x > 0 U y < 1) U z > 2.5", "(x > 0 U y < 1) U z > 2.5"),
        ("F (x > 0 U y < 1)", "F (x > 0 U y < 1)"),
        ("(not x > 0) U (G y < 1)", "not x > 0 U G y < 1"),
        ("x > 0 U (y < 1 and z > 2.5)", "x > 0 U (y < 1 and z > 2.5)"),
        ("not not x > 0", "not not x > 0"),
        # arithmetic
        ("x+1>=y*2", "x + 1 >= y * 2"),
        ("(x + 1) * y <= 0", "(x + 1) * y <= 0"),
        ("x - (y - z) > 0", "x - (y - z) > 0"),
        ("(x - y) - z > 0", "x - y - z > 0"),
        ("x / (y * z) > 0", "x / (y * z) > 0"),
        ("-x^2 > 0", "-x^2 > 0"),
        ("(-x)^2 > 0", "(-x)^2 > 0"),
        ("(x^y)^z > 0", "(x^y)^z > 0"),
        ("x^(y^z) > 0", "x^y^z > 0"),
        ("2^-1 > x", "2^-1 > x"),
        ("-(x + y) < -1.5", "-(x + y) < -1.5"),
        ("x - -1 > 0", "x - -1 > 0"),
        ("norm(x,y - 1) < 2", "norm(x, y - 1) < 2"),
        ("abs(x) > 1e-3", "abs(x) > 0.001"),
        ("x > 2.5E+2", "x > 250"),
        ("x > 1e-5", "x > 1e-05"),
        ("x > 1e20", "x > 1e+20"),
    ],
)
def test_format_formula(text, expected):
    assert format_formula(parse_formula(text)) == expected
    # the output is a fixed point
    assert format_formula(parse_formula(expected)) == expected


def test_nested_and_inside_and_is_parenthesised():
    # The parser never builds this (it flattens), but the printer must not lose the structure.
    assert format_formula(A.And((A.And((X, Y)), Z))) == "(x > 0 and y < 1) and z > 2.5"
    assert format_formula(A.Or((X, A.Or((Y, Z))))) == "x > 0 or (y < 1 or z > 2.5)"


def test_format_number():
    assert format_number(2.0) == "2"
    assert format_number(-3.0) == "-3"
    assert format_number(0.1) == "0.1"
    assert format_number(2.5) == "2.5"
    assert format_number(INF) == "inf"
    assert format_number(-INF) == "-inf"
    assert format_number(1e-7) == "1e-07"


def test_format_interval():
    assert format_interval(A.Interval()) == ""
    assert format_interval(A.Interval(0.0, INF)) == ""
    assert format_interval(A.Interval(0.0, 5.0)) == "[0, 5]"
    assert format_interval(A.Interval(1.5, INF)) == "[1.5, inf]"


def test_format_expression():
    expr = A.BinaryOp("*", A.BinaryOp("+", A.Name("x"), A.Number(1.0)), A.Negate(A.Name("y")))
    assert format_expression(expr) == "(x + 1) * -y"


def test_format_rejects_non_nodes():
    with pytest.raises(TypeError):
        format_formula(A.Name("x"))  # an expression is not a formula
    with pytest.raises(TypeError):
        format_expression(X)  # and a formula is not an expression


def test_infinite_literal_round_trips():
    """`1e400` overflows to an infinite Number; printing it must not turn it into a signal.

    Today `x > 1e400` parses to Predicate(x, '>', Number(inf)), which prints as `x > inf`,
    which re-parses as a comparison with a *signal* named `inf`. Either the parser should
    reject the literal (a located SpecError is fine here) or the round trip must hold.
    """
    try:
        phi = parse_formula("x > 1e400")
    except SpecError as err:
        assert (err.line, err.column) == (1, 5)
        return
    assert parse_formula(format_formula(phi)) == phi


# ----------------------------------------------------------------------------- round trip

NAMES = ("x", "y")
RELS = ("<", "<=", ">", ">=", "==")
UNARY_FUNCTIONS = ("abs", "sqrt", "exp", "log", "sin", "cos")
VARIADIC_FUNCTIONS = ("min", "max", "norm")

# finite, and without -0.0 (which prints as "-0" and is equal anyway)
finite = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False).map(lambda v: v + 0.0)
times = st.floats(0.0, 1e4, allow_nan=False, allow_infinity=False).map(lambda v: v + 0.0)


@st.composite
def intervals(draw) -> A.Interval:
    if draw(st.integers(0, 3)) == 0:
        return A.Interval()
    lo = draw(st.one_of(times, st.sampled_from((0.0, 0.5, 1.0, 2.5, 10.0))))
    hi = INF if draw(st.booleans()) else lo + draw(st.one_of(times, st.just(0.0)))
    return A.Interval(lo, hi)


@st.composite
def expressions(draw, depth: int = 2) -> A.Expr:
    if depth == 0 or draw(st.integers(0, 2)) == 0:
        if draw(st.booleans()):
            return A.Number(draw(finite))
        return A.Name(draw(st.sampled_from(NAMES)))
    kind = draw(st.sampled_from(("binary", "binary", "negate", "call1", "calln")))
    if kind == "binary":
        op = draw(st.sampled_from("+-*/^"))
        return A.BinaryOp(op, draw(expressions(depth - 1)), draw(expressions(depth - 1)))
    if kind == "negate":
        # the parser folds -<number> into a negative Number, so negate non-numbers only
        operand = draw(expressions(depth - 1).filter(lambda e: not isinstance(e, A.Number)))
        return A.Negate(operand)
    if kind == "call1":
        return A.Call(draw(st.sampled_from(UNARY_FUNCTIONS)), (draw(expressions(depth - 1)),))
    n = draw(st.integers(1, 3))
    args = tuple(draw(expressions(depth - 1)) for _ in range(n))
    return A.Call(draw(st.sampled_from(VARIADIC_FUNCTIONS)), args)


@st.composite
def predicates(draw) -> A.Predicate:
    return A.Predicate(draw(expressions()), draw(st.sampled_from(RELS)), draw(expressions()))


@st.composite
def formulas(draw, depth: int = 3) -> A.Formula:
    if depth == 0 or draw(st.integers(0, 3)) == 0:
        if draw(st.integers(0, 5)) == 0:
            return A.Constant(draw(st.booleans()))
        return draw(predicates())
    kind = draw(
        st.sampled_from(("not", "and", "or", "implies", "iff", "F", "G", "O", "H", "U", "R", "S"))
    )
    sub = formulas(depth - 1)
    if kind == "not":
        return A.Not(draw(sub))
    if kind in ("and", "or"):
        cls = A.And if kind == "and" else A.Or
        # the parser flattens chains: operands of an And are never Ands (same for Or)
        n = draw(st.integers(2, 3))
        ops = tuple(draw(sub.filter(lambda f, cls=cls: not isinstance(f, cls))) for _ in range(n))
        return cls(ops)
    if kind == "implies":
        return A.Implies(draw(sub), draw(sub))
    if kind == "iff":
        return A.Iff(draw(sub), draw(sub))
    if kind in ("F", "G", "O", "H"):
        cls = {"F": A.Eventually, "G": A.Always, "O": A.Once, "H": A.Historically}[kind]
        return cls(draw(intervals()), draw(sub))
    cls = {"U": A.Until, "R": A.Release, "S": A.Since}[kind]
    return cls(draw(intervals()), draw(sub), draw(sub))


@given(formulas())
def test_round_trip(phi):
    text = format_formula(phi)
    assert parse_formula(text) == phi, text
    # printing is idempotent
    assert format_formula(parse_formula(text)) == text


@given(expressions(depth=3))
def test_expression_round_trip(expr):
    phi = A.Predicate(expr, ">", A.Number(0.0))
    text = format_formula(phi)
    assert parse_formula(text) == phi, text


@given(formulas())
def test_parsing_is_insensitive_to_layout(phi):
    text = format_formula(phi)
    spread = text.replace(" ", "\n  ").replace("(", "( # c\n")
    assert parse_formula(spread) == phi
