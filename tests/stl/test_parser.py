"""The surface syntax: aliases, precedence, intervals, numbers, functions and located errors."""

from __future__ import annotations

import math

import pytest

from stlcg_cli import SpecError, parse_expression, parse_formula
from stlcg_cli.stl import ast as A  # noqa: N812

INF = math.inf


# ----------------------------------------------------------------------------- helpers


def num(v: float) -> A.Number:
    return A.Number(float(v))


def name(n: str) -> A.Name:
    return A.Name(n)


def gt(sig: str, v: float = 0.0) -> A.Predicate:
    return A.Predicate(A.Name(sig), ">", A.Number(float(v)))


def lt(sig: str, v: float = 0.0) -> A.Predicate:
    return A.Predicate(A.Name(sig), "<", A.Number(float(v)))


def iv(lo: float = 0.0, hi: float = INF) -> A.Interval:
    return A.Interval(float(lo), float(hi))


def lhs(text: str) -> A.Expr:
    """The left side of a `expr > 0` predicate."""
    f = parse_formula(f"{text} > 0")
    assert isinstance(f, A.Predicate)
    assert f.rel == ">" and f.right == num(0)
    return f.left


X, Y, Z = gt("x"), gt("y"), gt("z")


# ----------------------------------------------------------------------------- aliases

ALIASES = [
    # (template, canonical, aliases)
    ("{} x > 0", "not", ["!"]),
    ("x > 0 {} y > 0", "and", ["&", "&&"]),
    ("x > 0 {} y > 0", "or", ["|", "||"]),
    ("x > 0 {} y > 0", "implies", ["->"]),
    ("x > 0 {} y > 0", "iff", ["<->"]),
    ("{} x > 0", "eventually", ["F"]),
    ("{}[1, 5] x > 0", "eventually", ["F"]),
    ("{} x > 0", "always", ["G"]),
    ("{}[2.5, inf] x > 0", "always", ["G"]),
    ("{} x > 0", "once", ["O"]),
    ("{}[0, 3] x > 0", "once", ["O"]),
    ("{} x > 0", "historically", ["H"]),
    ("{}[0, 3] x > 0", "historically", ["H"]),
    ("x > 0 {} y > 0", "until", ["U"]),
    ("x > 0 {}[0, 5] y > 0", "until", ["U"]),
    ("x > 0 {} y > 0", "release", ["R"]),
    ("x > 0 {}[1, 2] y > 0", "release", ["R"]),
    ("x > 0 {} y > 0", "since", ["S"]),
    ("x > 0 {}[0, 4] y > 0", "since", ["S"]),
]


@pytest.mark.parametrize(
    ("template", "canonical", "alias"),
    [(t, c, a) for t, c, aliases in ALIASES for a in aliases],
)
def test_alias_parses_like_canonical_keyword(template, canonical, alias):
    assert parse_formula(template.format(alias)) == parse_formula(template.format(canonical))


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("not x > 0", A.Not(X)),
        ("x > 0 and y > 0", A.And((X, Y))),
        ("x > 0 or y > 0", A.Or((X, Y))),
        ("x > 0 implies y > 0", A.Implies(X, Y)),
        ("x > 0 iff y > 0", A.Iff(X, Y)),
        ("eventually x > 0", A.Eventually(iv(), X)),
        ("always x > 0", A.Always(iv(), X)),
        ("once x > 0", A.Once(iv(), X)),
        ("historically x > 0", A.Historically(iv(), X)),
        ("x > 0 until y > 0", A.Until(iv(), X, Y)),
        ("x > 0 release y > 0", A.Release(iv(), X, Y)),
        ("x > 0 since y > 0", A.Since(iv(), X, Y)),
        ("true", A.Constant(True)),
        ("false", A.Constant(False)),
    ],
)
def test_canonical_keywords_build_their_nodes(text, expected):
    assert parse_formula(text) == expected


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("!x>0", A.Not(X)),
        ("x>0&&y>0", A.And((X, Y))),
        ("x>0&y>0", A.And((X, Y))),
        ("x>0||y>0", A.Or((X, Y))),
        ("x>0|y>0", A.Or((X, Y))),
        ("x>0->y>0", A.Implies(X, Y)),
        ("x>0<->y>0", A.Iff(X, Y)),
        ("F[0,5]x>0", A.Eventually(iv(0, 5), X)),
        ("x<-1", A.Predicate(name("x"), "<", num(-1))),
        ("x>-1", A.Predicate(name("x"), ">", num(-1))),
    ],
)
def test_symbolic_operators_need_no_spaces(text, expected):
    assert parse_formula(text) == expected


def test_keyword_prefixed_names_are_signals():
    assert parse_formula("Fx > 0") == gt("Fx")
    assert parse_formula("andy > 0 or notx < 0") == A.Or((gt("andy"), lt("notx")))
    assert parse_formula("inf_x > 0") == gt("inf_x")


def test_temporal_keyword_directly_followed_by_parenthesis():
    assert parse_formula("F(x > 0)") == A.Eventually(iv(), X)
    assert parse_formula("always(x > 0)") == A.Always(iv(), X)
    assert parse_formula("not(x > 0)") == A.Not(X)


def test_spans_do_not_take_part_in_equality():
    a = parse_formula("F[0, 5] x > 0")
    b = parse_formula("  F [ 0 ,5 ]\n   x>0")
    assert a == b
    assert a.span != b.span
    assert hash(a) == hash(b)


def test_spans_locate_nodes():
    f = parse_formula("x > 0 and\n  F[0, 5] y < 1")
    assert isinstance(f, A.And)
    ev = f.operands[1]
    assert (ev.span.line, ev.span.column) == (2, 3)
    assert (ev.interval.span.line, ev.interval.span.column) == (2, 4)


# ----------------------------------------------------------------------------- precedence


PRECEDENCE = [
    # the brief's example: unary temporal binds tighter than and
    ("F[0,5] x > 0 and G y < 1", A.And((A.Eventually(iv(0, 5), X), A.Always(iv(), lt("y", 1))))),
    ("not x > 0 and y > 0", A.And((A.Not(X), Y))),
    ("not (x > 0 and y > 0)", A.Not(A.And((X, Y)))),
    ("x > 0 and y > 0 or z > 0", A.Or((A.And((X, Y)), Z))),
    ("x > 0 or y > 0 and z > 0", A.Or((X, A.And((Y, Z))))),
    ("x > 0 or y > 0 implies z > 0", A.Implies(A.Or((X, Y)), Z)),
    ("x > 0 implies y > 0 or z > 0", A.Implies(X, A.Or((Y, Z)))),
    ("x > 0 implies y > 0 iff z > 0", A.Iff(A.Implies(X, Y), Z)),
    ("x > 0 iff y > 0 implies z > 0", A.Iff(X, A.Implies(Y, Z))),
    # implies is right-associative
    ("x > 0 implies y > 0 implies z > 0", A.Implies(X, A.Implies(Y, Z))),
    ("(x > 0 implies y > 0) implies z > 0", A.Implies(A.Implies(X, Y), Z)),
    # iff is left-associative
    ("x > 0 iff y > 0 iff z > 0", A.Iff(A.Iff(X, Y), Z)),
    ("x > 0 iff (y > 0 iff z > 0)", A.Iff(X, A.Iff(Y, Z))),
    # until / release / since: tighter than and, right-associative, looser than unary
    ("x > 0 U y > 0 and z > 0", A.And((A.Until(iv(), X, Y), Z))),
    ("x > 0 and y > 0 U z > 0", A.And((X, A.Until(iv(), Y, Z)))),
    ("x > 0 U y > 0 U z > 0", A.Until(iv(), X, A.Until(iv(), Y, Z))),
    ("(x > 0 U y > 0) U z > 0", A.Until(iv(), A.Until(iv(), X, Y), Z)),
    ("x > 0 R[1, 2] y > 0 S z > 0", A.Release(iv(1, 2), X, A.Since(iv(), Y, Z))),
    ("x > 0 S y > 0 U[0, 3] z > 0", A.Since(iv(), X, A.Until(iv(0, 3), Y, Z))),
    ("F x > 0 U G y > 0", A.Until(iv(), A.Eventually(iv(), X), A.Always(iv(), Y))),
    ("not x > 0 U y > 0", A.Until(iv(), A.Not(X), Y)),
    ("x > 0 U not y > 0", A.Until(iv(), X, A.Not(Y))),
    ("F (x > 0 U y > 0)", A.Eventually(iv(), A.Until(iv(), X, Y))),
    # unary operators nest
    ("not F G x > 0", A.Not(A.Eventually(iv(), A.Always(iv(), X)))),
    (
        "F[0, 1] not O[0, 2] H x > 0",
        A.Eventually(iv(0, 1), A.Not(A.Once(iv(0, 2), A.Historically(iv(), X)))),
    ),
    # a full ladder
    (
        "F[0,5] x > 0 and G y < 1 or z > 0 implies x > 0 iff y > 0",
        A.Iff(
            A.Implies(A.Or((A.And((A.Eventually(iv(0, 5), X), A.Always(iv(), lt("y", 1)))), Z)), X),
            Y,
        ),
    ),
    # constants are atoms
    ("x > 0 and true or false", A.Or((A.And((X, A.Constant(True))), A.Constant(False)))),
    # arithmetic binds tighter than comparison
    (
        "x + 1 > y * 2",
        A.Predicate(A.BinaryOp("+", name("x"), num(1)), ">", A.BinaryOp("*", name("y"), num(2))),
    ),
]


@pytest.mark.parametrize(("text", "expected"), PRECEDENCE, ids=[t for t, _ in PRECEDENCE])
def test_precedence_and_associativity(text, expected):
    assert parse_formula(text) == expected


@pytest.mark.parametrize(
    "text",
    [
        "x > 0 and y > 0 and z > 0",
        "(x > 0 and y > 0) and z > 0",
        "x > 0 and (y > 0 and z > 0)",
        "x > 0 & y > 0 && z > 0",
    ],
)
def test_and_chains_are_flattened(text):
    assert parse_formula(text) == A.And((X, Y, Z))


@pytest.mark.parametrize(
    "text",
    ["x > 0 or y > 0 or z > 0", "(x > 0 or y > 0) or z > 0", "x > 0 || (y > 0 | z > 0)"],
)
def test_or_chains_are_flattened(text):
    assert parse_formula(text) == A.Or((X, Y, Z))


def test_mixed_and_or_are_not_flattened_into_each_other():
    assert parse_formula("(x > 0 or y > 0) and z > 0") == A.And((A.Or((X, Y)), Z))
    assert parse_formula("x > 0 or (y > 0 and z > 0) or x > 0") == A.Or((X, A.And((Y, Z)), X))


def test_long_chain_is_one_node():
    text = " and ".join(f"x{i} > 0" for i in range(12))
    f = parse_formula(text)
    assert isinstance(f, A.And)
    assert f.operands == tuple(gt(f"x{i}") for i in range(12))


def test_redundant_parentheses_change_nothing():
    assert parse_formula("((((x > 0))))") == X
    assert parse_formula("(F[0, 5] (x > 0))") == A.Eventually(iv(0, 5), X)
    assert parse_formula("((x) + (1)) > (0)") == A.Predicate(
        A.BinaryOp("+", name("x"), num(1)), ">", num(0)
    )


# ----------------------------------------------------------------------------- arithmetic


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("-x^2", A.Negate(A.BinaryOp("^", name("x"), num(2)))),
        ("-2^2", A.Negate(A.BinaryOp("^", num(2), num(2)))),
        ("(-x)^2", A.BinaryOp("^", A.Negate(name("x")), num(2))),
        ("2^-1", A.BinaryOp("^", num(2), num(-1))),
        ("x^-y", A.BinaryOp("^", name("x"), A.Negate(name("y")))),
        ("x^y^z", A.BinaryOp("^", name("x"), A.BinaryOp("^", name("y"), name("z")))),
        ("(x^y)^z", A.BinaryOp("^", A.BinaryOp("^", name("x"), name("y")), name("z"))),
        ("x - y - z", A.BinaryOp("-", A.BinaryOp("-", name("x"), name("y")), name("z"))),
        ("x - (y - z)", A.BinaryOp("-", name("x"), A.BinaryOp("-", name("y"), name("z")))),
        ("x / y / z", A.BinaryOp("/", A.BinaryOp("/", name("x"), name("y")), name("z"))),
        ("x + y * z", A.BinaryOp("+", name("x"), A.BinaryOp("*", name("y"), name("z")))),
        ("(x + y) * z", A.BinaryOp("*", A.BinaryOp("+", name("x"), name("y")), name("z"))),
        ("x * y ^ 2", A.BinaryOp("*", name("x"), A.BinaryOp("^", name("y"), num(2)))),
        ("-x * y", A.BinaryOp("*", A.Negate(name("x")), name("y"))),
        ("2 * -x", A.BinaryOp("*", num(2), A.Negate(name("x")))),
        ("- -x", A.Negate(A.Negate(name("x")))),
        ("x - -1", A.BinaryOp("-", name("x"), num(-1))),
        ("-(x + y)", A.Negate(A.BinaryOp("+", name("x"), name("y")))),
        ("-3", num(-3)),
        ("-(3)", num(-3)),
    ],
)
def test_arithmetic(text, expected):
    assert lhs(text) == expected


def test_negative_literal_is_folded_but_negated_signal_is_not():
    assert lhs("-1.5") == A.Number(-1.5)
    assert lhs("-x") == A.Negate(A.Name("x"))


@pytest.mark.parametrize(
    ("literal", "value"),
    [
        ("1", 1.0),
        ("0", 0.0),
        ("1.5", 1.5),
        (".5", 0.5),
        ("2.", 2.0),
        ("1e-3", 1e-3),
        ("1E3", 1000.0),
        ("2.5E+2", 250.0),
        ("1.e2", 100.0),
        (".5e1", 5.0),
        ("007", 7.0),
        ("123456789", 123456789.0),
    ],
)
def test_numbers(literal, value):
    assert parse_formula(f"x > {literal}") == A.Predicate(name("x"), ">", num(value))
    assert lhs(literal) == num(value)


# ----------------------------------------------------------------------------- intervals


@pytest.mark.parametrize(
    ("text", "lo", "hi"),
    [
        ("F x > 0", 0.0, INF),
        ("F[0, 10] x > 0", 0.0, 10.0),
        ("F[2, 2] x > 0", 2.0, 2.0),
        ("F[0.5, 1.25] x > 0", 0.5, 1.25),
        ("F[.5, 2.] x > 0", 0.5, 2.0),
        ("F[2.5, inf] x > 0", 2.5, INF),
        ("F[0, inf] x > 0", 0.0, INF),
        ("F[1e1, 1e2] x > 0", 10.0, 100.0),
        ("F[1e-1, 2.5E+1] x > 0", 0.1, 25.0),
        ("F [ 1 , 3 ] x > 0", 1.0, 3.0),
        ("F[\n 1,\n 3\n] x > 0", 1.0, 3.0),
    ],
)
def test_intervals(text, lo, hi):
    f = parse_formula(text)
    assert isinstance(f, A.Eventually)
    assert (f.interval.lo, f.interval.hi) == (lo, hi)
    assert f == A.Eventually(A.Interval(lo, hi), X)


@pytest.mark.parametrize(
    ("keyword", "cls"),
    [("F", A.Eventually), ("G", A.Always), ("O", A.Once), ("H", A.Historically)],
)
def test_unary_temporal_intervals(keyword, cls):
    assert parse_formula(f"{keyword}[1, 4] x > 0") == cls(iv(1, 4), X)
    assert parse_formula(f"{keyword} x > 0") == cls(iv(), X)


@pytest.mark.parametrize(("keyword", "cls"), [("U", A.Until), ("R", A.Release), ("S", A.Since)])
def test_binary_temporal_intervals(keyword, cls):
    assert parse_formula(f"x > 0 {keyword}[0, 5] y > 0") == cls(iv(0, 5), X, Y)
    assert parse_formula(f"x > 0 {keyword}[1.5, inf] y > 0") == cls(iv(1.5, INF), X, Y)
    assert parse_formula(f"x > 0 {keyword} y > 0") == cls(iv(), X, Y)


def test_default_interval_is_zero_to_infinity():
    f = parse_formula("G x > 0")
    assert f.interval.lo == 0.0 and math.isinf(f.interval.hi)
    assert f.interval.is_default
    assert not parse_formula("G[0, 1] x > 0").interval.is_default
    assert parse_formula("G[0, inf] x > 0").interval.is_default


# ----------------------------------------------------------------------------- layout


def test_comments_and_newlines():
    text = """
    # reach the goal within ten seconds
    F[0, 10] x > 0   # trailing comment
        and          # another
    G (
        y < 1        # stay below one
    )
    # the end
    """
    assert parse_formula(text) == A.And((A.Eventually(iv(0, 10), X), A.Always(iv(), lt("y", 1))))


def test_comment_does_not_swallow_next_line():
    assert parse_formula("x > 0 # and y > 0\nor z > 0") == A.Or((X, Z))


def test_windows_newlines_and_tabs():
    assert parse_formula("x > 0\r\n\tand\r\n\ty > 0\r\n") == A.And((X, Y))


# ----------------------------------------------------------------------------- functions


@pytest.mark.parametrize("fn", ["abs", "sqrt", "exp", "log", "sin", "cos"])
def test_unary_functions(fn):
    assert lhs(f"{fn}(x)") == A.Call(fn, (name("x"),))
    assert lhs(f"{fn}(x - 1)") == A.Call(fn, (A.BinaryOp("-", name("x"), num(1)),))


@pytest.mark.parametrize("fn", ["min", "max", "norm"])
def test_variadic_functions(fn):
    assert lhs(f"{fn}(x)") == A.Call(fn, (name("x"),))
    assert lhs(f"{fn}(x, y)") == A.Call(fn, (name("x"), name("y")))
    assert lhs(f"{fn}(x, y, 1, -z)") == A.Call(
        fn, (name("x"), name("y"), num(1), A.Negate(name("z")))
    )


def test_nested_calls():
    assert lhs("exp(log(abs(sqrt(x))))") == A.Call(
        "exp", (A.Call("log", (A.Call("abs", (A.Call("sqrt", (name("x"),)),)),)),)
    )
    assert lhs("norm(x - 1, y ^ 2) + sin(x)") == A.BinaryOp(
        "+",
        A.Call("norm", (A.BinaryOp("-", name("x"), num(1)), A.BinaryOp("^", name("y"), num(2)))),
        A.Call("sin", (name("x"),)),
    )


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("abs(x, y) > 0", "abs() takes 1 argument, got 2"),
        ("sqrt() > 0", "sqrt() takes 1 argument, got 0"),
        ("cos(x, y, z) > 0", "cos() takes 1 argument, got 3"),
        ("min() > 0", "min() needs at least one argument"),
        ("norm() > 0", "norm() needs at least one argument"),
    ],
)
def test_function_arity(text, fragment):
    with pytest.raises(SpecError) as info:
        parse_formula(text)
    assert fragment in str(info.value)
    assert (info.value.line, info.value.column) == (1, 1)


def test_parse_expression():
    assert parse_expression("norm(px, py)") == A.Call("norm", (name("px"), name("py")))
    assert parse_expression("x") == name("x")
    assert parse_expression("-x^2 + 1") == A.BinaryOp(
        "+", A.Negate(A.BinaryOp("^", name("x"), num(2))), num(1)
    )
    with pytest.raises(SpecError, match="expected an arithmetic expression"):
        parse_expression("x > 0")


def test_named_formula_references():
    reach = parse_formula("F[0, 10] x > 0")
    safe = parse_formula("G y < 1")
    f = parse_formula("reach and safe", {"reach": reach, "safe": safe})
    assert f == A.And((reach, safe))
    with pytest.raises(SpecError, match="did you mean 'reach'") as info:
        parse_formula("reahc and safe", {"reach": reach, "safe": safe})
    assert (info.value.line, info.value.column) == (1, 1)


def test_spec_error_is_a_value_error():
    assert issubclass(SpecError, ValueError)
    with pytest.raises(ValueError):
        parse_formula("x >")


# ----------------------------------------------------------------------------- errors

# (spec, line, column, message fragment). Each was checked by hand: the column points at the
# offending token (or one past the end of the input for an unexpected end).
MALFORMED = [
    ("", 1, 1, "empty specification"),
    ("   \n  # just a comment\n", 1, 1, "empty specification"),
    ("x", 1, 1, "'x' is not a formula"),
    ("F x", 1, 3, "'x' is not a formula"),
    ("not x", 1, 5, "'x' is not a formula"),
    ("x > 0 and F y", 1, 13, "'y' is not a formula"),
    ("x + 1", 1, 1, "found an arithmetic expression"),
    ("F[0, 5] (x + 1)", 1, 10, "must be a formula, not an arithmetic expression"),
    ("x > 0 implies 1", 1, 15, "must be a formula, not an arithmetic expression"),
    ("(x > 0) + 1 > 0", 1, 2, "must be an arithmetic expression, not a formula"),
    ("norm(x > 0) > 1", 1, 6, "must be an arithmetic expression, not a formula"),
    ("true > 0", 1, 1, "must be an arithmetic expression, not a formula"),
    ("foo(x) > 0", 1, 1, "unknown function 'foo'"),
    ("x > 0 and nrom(x, y) < 1", 1, 11, "unknown function 'nrom' (did you mean 'norm'?)"),
    ("abs(x, y) > 0", 1, 1, "abs() takes 1 argument, got 2"),
    ("F[5, 2] x > 0", 1, 2, "empty interval [5, 2]"),
    ("x > 0 U[3, 1.5] y > 0", 1, 8, "empty interval [3, 1.5]"),
    ("F[-1, 2] x > 0", 1, 3, "must be >= 0"),
    ("G[0, -2] x > 0", 1, 6, "must be >= 0"),
    ("F[inf, inf] x > 0", 1, 3, "lower bound of an interval must be finite"),
    ("F[1 2] x > 0", 1, 5, "unexpected '2'"),
    ("F[1, 2 x > 0", 1, 8, "unexpected 'x'"),
    ("F[0,5]", 1, 7, "unexpected end of input"),
    ("x >", 1, 4, "unexpected end of input"),
    ("x > 0 and", 1, 10, "unexpected end of input"),
    ("(x > 0", 1, 7, "unexpected end of input; expected ')'"),
    ("x > 0)", 1, 6, "unexpected ')'"),
    ("x $ 0", 1, 3, "unexpected character '$'"),
    ("x > 0 > 1", 1, 7, "unexpected '>'"),
    ("x >= 0 <= 1", 1, 8, "unexpected '<='"),
    ("x > 0 x", 1, 7, "unexpected 'x'"),
    ("x > 0 & & y > 0", 1, 9, "unexpected '&'"),
    ("F > 0", 1, 3, "unexpected '>'"),
    # multi-line specs: the error is on line 2 or 3
    ("x > 1 and\n  y @ 2", 2, 5, "unexpected character '@'"),
    ("x > 1 and\n  F[3, 1] y > 0", 2, 4, "empty interval [3, 1]"),
    ("x < 1\nand\ny >", 3, 4, "unexpected end of input"),
    ("x > 1 and\ny > 2 and\n  q", 3, 3, "'q' is not a formula"),
    ("x > 1 and\ny > 2 or\n  (z > 0 + )", 3, 12, "unexpected ')'"),
    ("# header comment\nG[0, 1] (x > 0\n   and sinh(y) > 0)", 3, 8, "unknown function 'sinh'"),
    ("x > 0 and\n  G[-3, 1] y > 0", 2, 5, "must be >= 0"),
]


@pytest.mark.parametrize(
    ("text", "line", "column", "fragment"), MALFORMED, ids=[repr(m[0]) for m in MALFORMED]
)
def test_malformed_specs_are_located(text, line, column, fragment):
    with pytest.raises(SpecError) as info:
        parse_formula(text)
    err = info.value
    assert (err.line, err.column) == (line, column), str(err)
    assert fragment in str(err)
    # the rendering repeats the offending line with a caret under the column
    rendered = str(err).splitlines()
    assert rendered[0].startswith(f"{line}:{column}: ")
    lines = text.splitlines() or [""]
    if line <= len(lines):
        assert rendered[1] == "    " + lines[line - 1].expandtabs(1)
        assert rendered[2] == "    " + " " * (column - 1) + "^"


def test_source_is_named_in_errors():
    with pytest.raises(SpecError) as info:
        parse_formula("x > 0 and\nF y", source="mission.stl")
    assert info.value.source == "mission.stl"
    assert str(info.value).startswith("mission.stl:2:3: ")


def test_unknown_function_lists_known_functions():
    with pytest.raises(SpecError) as info:
        parse_formula("foo(x) > 0")
    assert "known: abs, cos, exp, log, max, min, norm, sin, sqrt" in str(info.value)
    assert "did you mean" not in str(info.value)


def test_unexpected_end_lists_what_was_expected():
    with pytest.raises(SpecError) as info:
        parse_formula("x >")
    msg = str(info.value)
    assert "expected" in msg and "a name" in msg and "a number" in msg


# ----------------------------------------------------------------------------- known defects


@pytest.mark.parametrize(
    ("text", "column", "fragment"),
    [
        ("x > 0 and and y > 0", 11, "unexpected 'and'"),  # the second 'and' is the culprit
        ("x > 0 or or", 10, "unexpected 'or'"),
        ("and > 0", 1, "unexpected 'and'"),
        ("x > 0 U U > 1", 9, "unexpected 'U'"),
    ],
)
def test_keywords_are_not_signal_names(text, column, fragment):
    """Reserved words must not be read as signal names where the keyword is not expected.

    Lark's contextual lexer (the default for parser="lalr") lexes a keyword as NAME wherever
    the keyword itself cannot occur, so `and > 0` is accepted as a predicate on a signal
    called 'and', `x > 0 or or` says "'or' is not a formula ... (e.g. 'or > 0')", and in
    `x > 0 and and y > 0` the error points at 'y' (column 15) instead of the second 'and'.
    (`lexer="basic"` gives the expected errors.)
    """
    with pytest.raises(SpecError) as info:
        parse_formula(text)
    assert (info.value.line, info.value.column) == (1, column), str(info.value)
    assert fragment in str(info.value)
