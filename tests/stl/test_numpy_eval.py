"""The NumPy exact evaluator against the brute-force reference and the JAX exact path.

One semantics: random formulas over every operator (bounded and unbounded until, since and
release, past windows that are empty near t = 0, windows running past the end of the trace)
on random traces, compared with ``tests/stl/reference.py`` and with the JAX compiler in
float64; traces holding +-inf and NaN must give the same values, and NaN at the same samples,
on all three. Functions the reference lacks (abs, sqrt, exp, log, sin, cos, min, max, norm,
^) are compared with the JAX path and with Python's math module sample by sample.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import stlcg_cli as stl
from stlcg_cli.errors import SpecError
from stlcg_cli.stl import ast
from stlcg_cli.stl import compile as jax_compile
from stlcg_cli.stl.numpy_eval import (
    CLAMP,
    MAX,
    cumulative,
    evaluate,
    robustness_trace,
    sliding,
)
from tests.helpers import assert_trace_equal
from tests.stl.hand_cases import HAND, HAND_IDS
from tests.stl.reference import exact_trace
from tests.stl.strategies import GRID, SIGNALS, examples, formulas, scenarios, traces

REPO = Path(__file__).resolve().parents[2]


def numpy_trace(text: str, signals: dict, dt: float) -> np.ndarray:
    return robustness_trace(stl.parse_formula(text), signals, dt)


def jax_trace(text: str, signals: dict, dt: float) -> np.ndarray:
    return np.asarray(jax_compile.robustness(text, signals, dt, at="all"))


def assert_same(got: np.ndarray, want: np.ndarray, what: str) -> None:
    """Equal to float64 rounding, with infinities (signed) and NaN at the same samples."""
    got, want = np.asarray(got), np.asarray(want, dtype=np.float64)
    assert got.shape == want.shape, f"{what}: shape {got.shape}, expected {want.shape}"
    np.testing.assert_array_equal(np.isnan(got), np.isnan(want), err_msg=f"{what}: NaN")
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12, err_msg=what)


# ----------------------------------------------------------------------------- hand-computed


@pytest.mark.parametrize(("text", "node", "dt", "signals", "expected"), HAND, ids=HAND_IDS)
def test_hand_computed_numpy_and_jax(text, node, dt, signals, expected):
    assert_trace_equal(numpy_trace(text, signals, dt), expected, f"numpy {text!r}")
    assert_trace_equal(jax_trace(text, signals, dt), expected, f"jax {text!r}")
    start = stl.robustness(text, signals, dt=dt)
    assert isinstance(start, float)
    assert start == expected[0] or math.isclose(start, expected[0], rel_tol=1e-12)


# ----------------------------------------------------------------------------- random


@settings(max_examples=examples(300))
@given(sc=scenarios(max_n=30))
def test_random_formulas_match_reference(sc):
    assert_trace_equal(numpy_trace(sc.text, sc.signals, sc.dt), sc.expected, sc.text)


@settings(max_examples=examples(100))
@given(sc=scenarios(max_depth=2, temporal_top=True, max_n=40))
def test_random_temporal_operators_match_reference(sc):
    assert_trace_equal(numpy_trace(sc.text, sc.signals, sc.dt), sc.expected, sc.text)


@settings(max_examples=examples(25))
@given(sc=scenarios(max_n=30), data=st.data())
def test_random_formulas_match_jax(sc, data):
    """The JAX exact path (float64) on the same formula and on more traces of that length."""
    batch = [sc.signals] + [data.draw(traces(sc.n), label=f"trace {i}") for i in range(3)]
    for signals in batch:
        assert_same(
            numpy_trace(sc.text, signals, sc.dt), jax_trace(sc.text, signals, sc.dt), sc.text
        )


SPECIAL = (math.inf, -math.inf, math.nan)


def special_traces(n: int):
    """Traces where about one sample in five is +inf, -inf or NaN."""
    elements = st.one_of(
        st.sampled_from(GRID),
        st.floats(-2.0, 2.0, allow_nan=False, width=64),
        st.sampled_from(SPECIAL),
        st.sampled_from(GRID),
        st.floats(-2.0, 2.0, allow_nan=False, width=64),
    )
    return st.fixed_dictionaries(
        {name: hnp.arrays(np.float64, (n,), elements=elements) for name in SIGNALS}
    )


@settings(max_examples=examples(200))
@given(data=st.data())
def test_infinities_and_nan_match_reference(data):
    """NaN propagates through every max/min, so the definitions give NaN exactly where some
    sample they read is NaN; the NumPy path must agree value for value, NaN for NaN."""
    dt = data.draw(st.sampled_from((1.0, 0.5)), label="dt")
    node = data.draw(formulas(dt, max_depth=3), label="formula")
    n = data.draw(st.integers(1, 20), label="n")
    signals = data.draw(special_traces(n), label="signals")
    from tests.stl.reference import to_text

    text = to_text(node)
    with np.errstate(all="ignore"):
        want = exact_trace(node, signals, dt)
    assert_same(numpy_trace(text, signals, dt), want, text)


@settings(max_examples=examples(15))
@given(data=st.data())
def test_infinities_and_nan_match_jax(data):
    dt = data.draw(st.sampled_from((1.0, 0.5)), label="dt")
    node = data.draw(formulas(dt, max_depth=3), label="formula")
    n = data.draw(st.integers(1, 20), label="n")
    from tests.stl.reference import to_text

    text = to_text(node)
    for i in range(3):
        signals = data.draw(special_traces(n), label=f"signals {i}")
        assert_same(numpy_trace(text, signals, dt), jax_trace(text, signals, dt), text)


@pytest.mark.parametrize(
    "text",
    [
        "(x >= 0) U (y <= 0)",
        "(x >= 0) U[3, 40] (y <= 0)",
        "(x >= 0) U[0, 7] (y <= 0)",
        "(x >= 0) R[2, 33] (y <= 0.5)",
        "(x >= -0.5) S (y <= 0)",
        "(x >= -0.5) S[5, 64] (y <= 0)",
        "F[10, 250] x > 1.9 and G[0, 3] y < 1.5",
        "H[4, 1999] x > -1.99 or O[0, 129] y > 1.99",
        "G (x > -1 -> F[0, 50] y < 0)",
    ],
)
def test_long_traces_match_reference(text):
    """Windows and chains much longer than one block of the scans, at every sample."""
    rng = np.random.default_rng(len(text))
    n = 1500
    signals = {name: rng.uniform(-2.0, 2.0, n) for name in SIGNALS}
    signals["x"][rng.integers(0, n, 30)] = 1.95  # ties and rare events
    node = _reference_node(text)
    assert_trace_equal(numpy_trace(text, signals, 1.0), exact_trace(node, signals, 1.0), text)


def _reference_node(text: str) -> tuple:
    """The reference tuple of a parsed formula (predicates `expr REL number` only)."""

    def expr(e: ast.Expr) -> tuple:
        if isinstance(e, ast.Name):
            return ("sig", e.name)
        if isinstance(e, ast.Number):
            return ("num", e.value)
        if isinstance(e, ast.Negate):
            return ("neg", expr(e.operand))
        raise ValueError(e)

    def interval(i: ast.Interval) -> tuple[float, float]:
        return (i.lo, i.hi)

    def node(f: ast.Formula) -> tuple:
        if isinstance(f, ast.Predicate):
            return ("pred", expr(f.left), f.rel, expr(f.right))
        if isinstance(f, ast.And):
            return ("and", *map(node, f.operands))
        if isinstance(f, ast.Or):
            return ("or", *map(node, f.operands))
        if isinstance(f, ast.Implies):
            return ("implies", node(f.left), node(f.right))
        kinds = {ast.Eventually: "F", ast.Always: "G", ast.Once: "O", ast.Historically: "H"}
        if type(f) in kinds:
            return (kinds[type(f)], interval(f.interval), node(f.operand))
        kinds = {ast.Until: "U", ast.Release: "R", ast.Since: "S"}
        return (kinds[type(f)], interval(f.interval), node(f.left), node(f.right))

    return node(stl.parse_formula(text))


# ----------------------------------------------------------------------------- scans


@settings(max_examples=examples(100))
@given(
    n=st.integers(1, 70),
    length=st.one_of(st.none(), st.integers(1, 80)),
    seed=st.integers(0, 2**32 - 1),
)
def test_sliding_clamp_equals_sequential_composition(n, length, seed):
    """The clamp monoid's sliding window equals composing the clamps one by one."""
    rng = np.random.default_rng(seed)
    phi = rng.choice([-1.0, 0.0, 0.5, 1.0, math.inf, -math.inf], n)
    psi = rng.choice([-1.0, 0.0, 0.5, 1.0, math.inf, -math.inf], n)
    lo, hi = sliding((np.minimum(phi, psi), phi), length, CLAMP)
    for s in range(n):
        end = n if length is None else min(s + length, n)
        x_lo, x_hi = -math.inf, math.inf  # the identity clamp
        for i in reversed(range(s, end)):  # the latest step applied first
            x_lo = min(phi[i], max(min(phi[i], psi[i]), x_lo))
            x_hi = min(phi[i], max(min(phi[i], psi[i]), x_hi))
        assert (lo[s], hi[s]) == (x_lo, x_hi), (s, length)


@settings(max_examples=examples(60))
@given(st.integers(1, 200), st.booleans(), st.integers(0, 2**32 - 1))
def test_generic_scan_equals_ufunc_accumulate(n, reverse, seed):
    """The pairwise scan (used for clamps) run on max gives np.maximum.accumulate."""
    x = np.random.default_rng(seed).normal(size=(3, n))
    generic = MAX._replace(ufunc=None)
    (got,) = cumulative((x,), generic, reverse=reverse)
    (want,) = cumulative((x,), MAX, reverse=reverse)
    np.testing.assert_array_equal(got, want)


# ----------------------------------------------------------------------------- expressions

FUNCTION_SPECS = [
    "abs(x) - 0.5 > y",
    "sqrt(x) > 0.3",  # NaN where x < 0
    "exp(x) <= 2 * y + 1",
    "log(x) < y",  # NaN where x < 0, -inf at 0
    "sin(x) + cos(y) >= 0.2",
    "min(x, y, 0.3) > -1",
    "max(x, 0.5) - y >= 0",
    "norm(x, y - 1, 0.5) <= 1.5",
    "x ^ 2 + y ^ 3 <= 2",
    "x / y >= 1",  # +-inf where y = 0, NaN at 0 / 0
    "-x ^ 2 > -1",
    "G[0, 2] (abs(x - y) < 1) and F (norm(x, y) > 1.8)",
]

_MATH = {
    "abs": abs,
    "sqrt": lambda v: math.sqrt(v) if v >= 0 else math.nan,
    "exp": math.exp,
    "log": lambda v: math.log(v) if v > 0 else (-math.inf if v == 0 else math.nan),
    "sin": math.sin,
    "cos": math.cos,
    "min": lambda *a: math.nan if any(map(math.isnan, a)) else min(a),
    "max": lambda *a: math.nan if any(map(math.isnan, a)) else max(a),
    "norm": lambda *a: math.sqrt(sum(v * v for v in a)),
}


def _python_value(e: ast.Expr, sample: dict[str, float]) -> float:
    """An expression at one sample, in plain Python floats."""
    if isinstance(e, ast.Number):
        return e.value
    if isinstance(e, ast.Name):
        return sample[e.name]
    if isinstance(e, ast.Negate):
        return -_python_value(e.operand, sample)
    if isinstance(e, ast.Call):
        return _MATH[e.function](*(_python_value(a, sample) for a in e.args))
    a, b = _python_value(e.left, sample), _python_value(e.right, sample)
    if e.op == "/":
        if b == 0:
            return math.nan if a == 0 or math.isnan(a) else math.copysign(math.inf, a) * (
                math.copysign(1.0, b))
        return a / b
    if e.op == "^":
        try:
            return a**b if not (a < 0 and not float(b).is_integer()) else math.nan
        except OverflowError:
            return math.inf
    return {"+": a + b, "-": a - b, "*": a * b}[e.op]


@pytest.mark.parametrize("text", FUNCTION_SPECS)
def test_functions_match_jax(text):
    rng = np.random.default_rng(3)
    n = 64
    signals = {"x": rng.uniform(-2, 2, n), "y": rng.uniform(-2, 2, n)}
    signals["x"][:4] = [0.0, -1.0, 1.0, 0.0]
    signals["y"][:4] = [0.0, 0.0, 1.0, -0.0]
    assert_same(numpy_trace(text, signals, 1.0), jax_trace(text, signals, 1.0), text)


@pytest.mark.parametrize("text", [t for t in FUNCTION_SPECS if not t.startswith("G[")])
def test_function_predicates_match_python_math(text):
    """Predicates over functions, checked sample by sample with Python's math module."""
    rng = np.random.default_rng(5)
    n = 40
    signals = {"x": rng.uniform(-2, 2, n), "y": rng.uniform(-2, 2, n)}
    signals["x"][:3] = [0.0, -1.0, 0.0]
    signals["y"][:3] = [0.0, 0.0, 2.0]
    pred = stl.parse_formula(text)
    assert isinstance(pred, ast.Predicate)
    want = []
    for i in range(n):
        sample = {k: float(v[i]) for k, v in signals.items()}
        lhs, rhs = _python_value(pred.left, sample), _python_value(pred.right, sample)
        want.append(lhs - rhs if pred.rel in (">", ">=") else rhs - lhs)
    assert_same(numpy_trace(text, signals, 1.0), np.array(want), text)


def test_equality_relation_margin():
    """A `==` predicate has margin 0 - |a - b|, in both paths (one relation table)."""
    phi = ast.Predicate(ast.Name("x"), "==", ast.Number(0.5))
    signals = {"x": np.array([0.5, 1.0, -1.0])}
    got = robustness_trace(phi, signals, 1.0)
    np.testing.assert_array_equal(got, [0.0, -0.5, -1.5])
    assert not np.signbit(got[0]), "equality shows as 0, not -0"
    assert_same(got, np.asarray(jax_compile.robustness(phi, signals, 1.0, at="all")), "==")
    with pytest.raises(SpecError, match="unknown comparison '~'"):
        robustness_trace(ast.Predicate(ast.Name("x"), "~", ast.Number(0.5)), {"x": [1.0]}, 1.0)


# ----------------------------------------------------------------------------- API


def test_evaluate_parts_are_top_level_subformulas_at_t0():
    signals = {"x": np.array([0.0, 3.0, 1.0]), "y": np.array([1.0, 1.0, -1.0])}
    phi = stl.parse_formula("F[0, 1] x > 2 and G y > -2 and x < 1")
    ev = evaluate(phi, signals, 1.0)
    assert [stl.format_formula(f) for f, _ in ev.parts] == [
        "F[0, 1] x > 2", "G y > -2", "x < 1"
    ]
    assert [v for _, v in ev.parts] == [1.0, 1.0, 1.0]
    assert ev.value == 1.0
    np.testing.assert_array_equal(ev.trace, [1.0, -2.0, -1.0])


def test_robustness_api_types_and_errors():
    signals = {"x": [0.0, 1.0, 2.0], "y": np.array([2.0, 1.0, 0.0])}
    start = stl.robustness("F x > 1.5", signals, dt=0.5)
    assert type(start) is float and start == 0.5
    trace = stl.robustness("F x > 1.5", signals, dt=0.5, at="all")
    assert isinstance(trace, np.ndarray) and trace.dtype == np.float64
    np.testing.assert_array_equal(trace, [0.5, 0.5, 0.5])
    with pytest.raises(ValueError, match="at must be"):
        stl.robustness("x > 0", signals, dt=1.0, at="end")
    with pytest.raises(SpecError, match="no signal 'z'"):
        stl.robustness("z > 0", signals, dt=1.0)
    with pytest.raises(SpecError, match="differ in length"):
        stl.robustness("x > y", {"x": [1.0, 2.0], "y": [1.0]}, dt=1.0)
    with pytest.raises(SpecError, match="empty"):
        stl.robustness("x > 0", {"x": []}, dt=1.0)
    with pytest.raises(SpecError, match="not a multiple of the sample time") as err:
        stl.robustness("F[0, 0.3] x > 0", signals, dt=0.5)
    assert err.value.line == 1 and err.value.column == 2
    # constants only: the trace length comes from the signals given
    np.testing.assert_array_equal(stl.robustness("true", signals, 1.0, at="all"), [np.inf] * 3)


def test_robustness_smoothing_still_uses_jax():
    signals = {"x": np.array([0.0, 1.0, 2.0])}
    got = stl.robustness("F x > 1.5", signals, dt=0.5, smoothing=10.0)
    want = math.log(sum(math.exp(10 * (v - 1.5)) for v in (0.0, 1.0, 2.0))) / 10
    assert got == pytest.approx(want, rel=1e-6)


def test_exact_robustness_does_not_import_jax():
    code = (
        "import sys\n"
        "import numpy as np\n"
        "import stlcg_cli as stl\n"
        "v = stl.robustness('(x >= 0) U[0, 2] (y <= 0) and O x > 0', "
        "{'x': np.ones(50), 'y': -np.ones(50)}, dt=0.5)\n"
        "assert v == 1.0, v\n"
        "print(sorted(m for m in sys.modules if m == 'jax' or m.startswith(('jax.', 'jaxlib'))))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=60,
        env={**os.environ, "PYTHONPATH": str(REPO)},
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"
