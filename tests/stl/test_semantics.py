"""Exact (non-smooth) robustness: the project against an independent brute-force reference.

* hand-computed traces for every operator, checked against the reference and the project
  (window edges at the end of the trace, empty past windows, unbounded and nested untils at
  t > 0, interval bounds in seconds that are not exact in binary);
* random formulas over every operator and random traces, whole robustness traces compared;
* `compile_formula` under jax.jit and jax.vmap against eager `robustness`.
"""

from __future__ import annotations

import math

import jax
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import stlcg_cli as stl
from tests.stl.reference import exact_trace, exact_trace_slow, to_text
from tests.stl.strategies import (
    SIGNALS,
    examples,
    formulas,
    scenarios,
    stack,
    traces,
)

INF = math.inf
RTOL = 1e-9
ATOL = 1e-12


def assert_trace_equal(got, want, what: str = "") -> None:
    """Equal up to float64 rounding; infinities must match exactly (sign included)."""
    got = np.asarray(got)
    want = np.asarray(want, dtype=np.float64)
    assert got.shape == want.shape, f"{what}: shape {got.shape}, expected {want.shape}"
    assert not np.isnan(got).any(), f"{what}: NaN in {got}"
    np.testing.assert_allclose(got, want, rtol=RTOL, atol=ATOL, err_msg=what)


def _sig(**columns) -> dict[str, np.ndarray]:
    return {k: np.asarray(v, dtype=np.float64) for k, v in columns.items()}


# ----------------------------------------------------------------------------- hand-computed
#
# (formula text, reference tuple, dt, signals, expected robustness at t = 0..N-1).
# Predicates are written `s >= 0` so that the predicate trace is the signal itself.

X5 = [0.0, 3.0, 1.0, 2.0, 5.0]
X5B = [0.0, 3.0, 1.0, 4.0, 2.0]
P_X = ("pred", ("sig", "x"), ">=", ("num", 0.0))
P_Y = ("pred", ("sig", "y"), ">=", ("num", 0.0))
P_Z = ("pred", ("sig", "z"), ">=", ("num", 0.0))
PHI_U = [-1.0, 2.0, 2.0, 2.0]  # phi violated only before t = 1
PSI_U = [-1.0, -1.0, 1.0, -1.0]

# fmt: off
HAND = [
    # --- predicates and expressions
    ("x >= 0.5", ("pred", ("sig", "x"), ">=", ("num", 0.5)), 1.0,
     _sig(x=[0, 1, 2]), [-0.5, 0.5, 1.5]),
    ("x < 0.5", ("pred", ("sig", "x"), "<", ("num", 0.5)), 1.0,
     _sig(x=[0, 1, 2]), [0.5, -0.5, -1.5]),
    ("(x + y) > 0.5", ("pred", ("add", ("sig", "x"), ("sig", "y")), ">", ("num", 0.5)), 1.0,
     _sig(x=[0, 1], y=[2, -3]), [1.5, -2.5]),
    ("(2 * y) <= z", ("pred", ("mul", ("num", 2.0), ("sig", "y")), "<=", ("sig", "z")), 1.0,
     _sig(y=[1, -1], z=[0, 0]), [-2.0, 2.0]),
    ("(x - 0.25) >= 0", ("pred", ("sub", ("sig", "x"), ("num", 0.25)), ">=", ("num", 0.0)), 1.0,
     _sig(x=[1, 0]), [0.75, -0.25]),
    ("(-(x)) >= (y / 2)",
     ("pred", ("neg", ("sig", "x")), ">=", ("div", ("sig", "y"), ("num", 2.0))), 1.0,
     _sig(x=[1, -1], y=[2, 4]), [-2.0, -1.0]),
    # --- boolean connectives and constants
    ("not (x >= 0)", ("not", P_X), 1.0, _sig(x=[1, -2]), [-1.0, 2.0]),
    ("! (x >= 0)", ("not", P_X), 1.0, _sig(x=[1, -2]), [-1.0, 2.0]),
    ("(x >= 0) and (y >= 0)", ("and", P_X, P_Y), 1.0,
     _sig(x=[1, -2], y=[0.5, 3]), [0.5, -2.0]),
    ("(x >= 0) || (y >= 0)", ("or", P_X, P_Y), 1.0,
     _sig(x=[1, -2], y=[0.5, 3]), [1.0, 3.0]),
    ("(x >= 0) & (y >= 0) && (z >= 0)", ("and", P_X, P_Y, P_Z), 1.0,
     _sig(x=[1, -2], y=[0.5, 3], z=[0.25, 4]), [0.25, -2.0]),
    ("(x >= 0) | (y >= 0) or (z >= 0)", ("or", P_X, P_Y, P_Z), 1.0,
     _sig(x=[1, -2], y=[0.5, 3], z=[0.25, 4]), [1.0, 4.0]),
    ("(x >= 0) implies (y >= 0)", ("implies", P_X, P_Y), 1.0,
     _sig(x=[1, -2], y=[0.5, 3]), [0.5, 3.0]),
    ("(x >= 0) <-> (y >= 0)", ("iff", P_X, P_Y), 1.0,
     _sig(x=[1, -2], y=[0.5, 3]), [0.5, -2.0]),
    ("true", ("const", True), 1.0, _sig(x=[1, -2]), [INF, INF]),
    ("false", ("const", False), 1.0, _sig(x=[1, -2]), [-INF, -INF]),
    ("(x >= 0) and true", ("and", P_X, ("const", True)), 1.0, _sig(x=[1, -2]), [1.0, -2.0]),
    ("(x >= 0) or true", ("or", P_X, ("const", True)), 1.0, _sig(x=[1, -2]), [INF, INF]),
    ("false -> (x >= 0)", ("implies", ("const", False), P_X), 1.0, _sig(x=[1, -2]), [INF, INF]),
    ("true -> (x >= 0)", ("implies", ("const", True), P_X), 1.0, _sig(x=[1, -2]), [1.0, -2.0]),
    ("(x >= 0) iff true", ("iff", P_X, ("const", True)), 1.0, _sig(x=[1, -2]), [1.0, -2.0]),
    ("(x >= 0) iff false", ("iff", P_X, ("const", False)), 1.0, _sig(x=[1, -2]), [-1.0, 2.0]),
    # --- F / G, windows running past the end of the trace
    ("F[1, 2] (x >= 0)", ("F", (1.0, 2.0), P_X), 1.0, _sig(x=X5), [3.0, 2.0, 5.0, 5.0, 5.0]),
    ("G[1, 2] (x >= 0)", ("G", (1.0, 2.0), P_X), 1.0, _sig(x=X5), [1.0, 1.0, 2.0, 5.0, 5.0]),
    ("F[2, 3] (x >= 0)", ("F", (2.0, 3.0), P_X), 1.0, _sig(x=X5B), [4.0, 4.0, 2.0, 2.0, 2.0]),
    ("G[2, 3] (x >= 0)", ("G", (2.0, 3.0), P_X), 1.0, _sig(x=X5B), [1.0, 2.0, 2.0, 2.0, 2.0]),
    ("F[3, 4] (x >= 0)", ("F", (3.0, 4.0), P_X), 1.0, _sig(x=X5B), [4.0, 2.0, 2.0, 2.0, 2.0]),
    ("eventually[7, 9] (x >= 0)", ("F", (7.0, 9.0), P_X), 1.0, _sig(x=X5B), [2.0] * 5),
    ("always[2, 2] (x >= 0)", ("G", (2.0, 2.0), P_X), 1.0, _sig(x=X5B),
     [1.0, 4.0, 2.0, 2.0, 2.0]),
    ("F (x >= 0)", ("F", None, P_X), 1.0, _sig(x=X5B), [4.0, 4.0, 4.0, 4.0, 2.0]),
    ("G (x >= 0)", ("G", None, P_X), 1.0, _sig(x=X5B), [0.0, 1.0, 1.0, 2.0, 2.0]),
    ("G[1, inf] (x >= 0)", ("G", (1.0, INF), P_X), 1.0, _sig(x=X5B), [1.0, 1.0, 2.0, 2.0, 2.0]),
    ("F[2, inf] (x >= 0)", ("F", (2.0, INF), P_X), 1.0, _sig(x=X5B), [4.0, 4.0, 2.0, 2.0, 2.0]),
    ("F[0, inf] (x >= 0)", ("F", (0.0, INF), P_X), 1.0, _sig(x=X5B), [4.0, 4.0, 4.0, 4.0, 2.0]),
    # interval bounds in seconds: dt = 0.5 and dt = 0.1 (0.3/0.1 and 0.7/0.1 are not whole
    # numbers in binary: the steps are round(a/dt), round(b/dt) = 3, 7)
    ("F[0.5, 1] (x >= 0)", ("F", (0.5, 1.0), P_X), 0.5, _sig(x=X5), [3.0, 2.0, 5.0, 5.0, 5.0]),
    ("F[0.1, 0.2] (x >= 0)", ("F", (0.1, 0.2), P_X), 0.1, _sig(x=X5),
     [3.0, 2.0, 5.0, 5.0, 5.0]),
    ("F[0.3, 0.7] (x >= 0)", ("F", (0.3, 0.7), P_X), 0.1,
     _sig(x=[5, 0, 1, 9, 2, 3, 4, 8, 6, 7]), [9, 8, 8, 8, 8, 7, 7, 7, 7, 7]),
    ("G[0.3, 0.7] (x >= 0)", ("G", (0.3, 0.7), P_X), 0.1,
     _sig(x=[5, 0, 1, 9, 2, 3, 4, 8, 6, 7]), [2, 2, 3, 4, 6, 6, 7, 7, 7, 7]),
    # a single sample: every future window is {0}
    ("F[2, 3] (x >= 0)", ("F", (2.0, 3.0), P_X), 1.0, _sig(x=[-0.5]), [-0.5]),
    ("G (x >= 0)", ("G", None, P_X), 1.0, _sig(x=[-0.5]), [-0.5]),
    ("(x >= 0) U[1, 2] (y >= 0)", ("U", (1.0, 2.0), P_X, P_Y), 1.0,
     _sig(x=[-0.5], y=[0.25]), [-0.5]),
    # --- until (non-strict: phi must hold on [t, t'] including t')
    ("(x >= 0) U (y >= 0)", ("U", None, P_X, P_Y), 1.0,
     _sig(x=[1, 2, -1, 3, 4], y=[-1, -2, -3, 0.5, -1]), [-1.0, -1.0, -1.0, 0.5, -1.0]),
    # phi fails only at t = 0: from t = 1 on it must not count (unbounded until at t > 0)
    ("(x >= 0) until (y >= 0)", ("U", None, P_X, P_Y), 1.0,
     _sig(x=PHI_U, y=PSI_U), [-1.0, 1.0, 1.0, -1.0]),
    ("(x >= 0) U[0, inf] (y >= 0)", ("U", (0.0, INF), P_X, P_Y), 1.0,
     _sig(x=PHI_U, y=PSI_U), [-1.0, 1.0, 1.0, -1.0]),
    ("(x >= 0) U[1, 2] (y >= 0)", ("U", (1.0, 2.0), P_X, P_Y), 1.0,
     _sig(x=PHI_U, y=PSI_U), [-1.0, 1.0, -1.0, -1.0]),
    ("(x >= 0) U[1, inf] (y >= 0)", ("U", (1.0, INF), P_X, P_Y), 1.0,
     _sig(x=PHI_U, y=PSI_U), [-1.0, 1.0, -1.0, -1.0]),
    # nested until, evaluated at t > 0
    ("((x >= 0) U (y >= 0)) U (z >= 0)", ("U", None, ("U", None, P_X, P_Y), P_Z), 1.0,
     _sig(x=PHI_U, y=PSI_U, z=[-2, 0.5, -2, 3]), [-1.0, 0.5, -1.0, -1.0]),
    # --- release
    ("(x >= 0) R (y >= 0)", ("R", None, P_X, P_Y), 1.0,
     _sig(x=[-3, 0.5, -1, -2], y=[1, -2, 3, -1]), [0.5, 0.5, -1.0, -1.0]),
    ("(x >= 0) release[1, 2] (y >= 0)", ("R", (1.0, 2.0), P_X, P_Y), 1.0,
     _sig(x=[-3, 0.5, -1, -2], y=[1, -2, 3, -1]), [0.5, 0.5, -1.0, -1.0]),
    ("(x >= 0) R (y >= 0)", ("R", None, P_X, P_Y), 1.0,
     _sig(x=PHI_U, y=PSI_U), [-1.0, 2.0, 2.0, 2.0]),
    # --- once / historically: empty windows near t = 0
    ("O (x >= 0)", ("O", None, P_X), 1.0, _sig(x=[1, 3, 0.5, 4, 2]), [1.0, 3.0, 3.0, 4.0, 4.0]),
    ("H (x >= 0)", ("H", None, P_X), 1.0, _sig(x=[1, 3, 0.5, 4, 2]), [1.0, 1.0, 0.5, 0.5, 0.5]),
    ("O[1, 2] (x >= 0)", ("O", (1.0, 2.0), P_X), 1.0, _sig(x=[1, 3, 0.5, 4, 2]),
     [-INF, 1.0, 3.0, 3.0, 4.0]),
    ("historically[1, 2] (x >= 0)", ("H", (1.0, 2.0), P_X), 1.0, _sig(x=[1, 3, 0.5, 4, 2]),
     [INF, 1.0, 1.0, 0.5, 0.5]),
    ("once[3, inf] (x >= 0)", ("O", (3.0, INF), P_X), 1.0, _sig(x=[1, 3, 0.5, 4, 2]),
     [-INF, -INF, -INF, 1.0, 3.0]),
    ("H[0, 10] (x >= 0)", ("H", (0.0, 10.0), P_X), 1.0, _sig(x=[1, 3, 0.5, 4, 2]),
     [1.0, 1.0, 0.5, 0.5, 0.5]),
    ("O[2, 3] (x >= 0)", ("O", (2.0, 3.0), P_X), 1.0, _sig(x=[-0.5]), [-INF]),
    ("(O[1, 2] (x >= 0)) or (y >= 0)", ("or", ("O", (1.0, 2.0), P_X), P_Y), 1.0,
     _sig(x=[5, 1, 2], y=[-1, -2, -3]), [-1.0, 5.0, 5.0]),
    ("G (H[1, 1] (x >= 0))", ("G", None, ("H", (1.0, 1.0), P_X)), 1.0,
     _sig(x=[5, 1, 2]), [1.0, 1.0, 1.0]),
    # --- since
    ("(x >= 0) S (y >= 0)", ("S", None, P_X, P_Y), 1.0,
     _sig(x=[-1, 2, 2, -0.5], y=[3, 1, -1, -2]), [-1.0, 1.0, 1.0, -0.5]),
    ("(x >= 0) since[1, 2] (y >= 0)", ("S", (1.0, 2.0), P_X, P_Y), 1.0,
     _sig(x=[-1, 2, 2, -0.5], y=[3, 1, -1, -2]), [-INF, -1.0, 1.0, -0.5]),
    ("(x >= 0) S[0, inf] (y >= 0)", ("S", (0.0, INF), P_X, P_Y), 1.0,
     _sig(x=[-1, 2, 2, -0.5], y=[3, 1, -1, -2]), [-1.0, 1.0, 1.0, -0.5]),
    # --- future of past and past of future
    ("F[1, 2] (O[1, 1] (x >= 0))", ("F", (1.0, 2.0), ("O", (1.0, 1.0), P_X)), 1.0,
     _sig(x=[1, 3, 0.5, 4, 2]), [3.0, 3.0, 4.0, 4.0, 4.0]),
    ("O[1, 1] (F[1, 2] (x >= 0))", ("O", (1.0, 1.0), ("F", (1.0, 2.0), P_X)), 1.0,
     _sig(x=[1, 3, 0.5, 4, 2]), [-INF, 3.0, 4.0, 4.0, 2.0]),
]
# fmt: on

HAND_IDS = [f"{i}:{case[0]}" for i, case in enumerate(HAND)]


@pytest.mark.parametrize(("text", "node", "dt", "signals", "expected"), HAND, ids=HAND_IDS)
def test_reference_hand_computed(text, node, dt, signals, expected):
    """The reference itself reproduces the hand-computed traces (both implementations)."""
    assert_trace_equal(exact_trace(node, signals, dt), expected, "reference")
    assert_trace_equal(exact_trace_slow(node, signals, dt), expected, "slow reference")


@pytest.mark.parametrize(("text", "node", "dt", "signals", "expected"), HAND, ids=HAND_IDS)
def test_project_hand_computed(text, node, dt, signals, expected):
    got = stl.robustness(text, signals, dt=dt, at="all")
    assert_trace_equal(got, expected, f"robustness({text!r}, at='all')")
    start = stl.robustness(text, signals, dt=dt)
    assert isinstance(start, float), f"at t = 0 robustness should be a float, got {type(start)}"
    assert start == expected[0] or math.isclose(start, expected[0], rel_tol=RTOL, abs_tol=ATOL)


def test_project_hand_computed_long_unbounded_until():
    """An unbounded until on a longer trace, every t: psi holds only at the last sample and phi
    fails once in the middle, so before the failure the until is bounded by it."""
    n = 12
    x = np.full(n, 2.0)
    x[5] = -0.75
    y = np.full(n, -1.0)
    y[-1] = 0.5
    want = np.where(np.arange(n) <= 5, -0.75, 0.5)
    signals = _sig(x=x, y=y)
    node = ("U", None, P_X, P_Y)
    assert_trace_equal(exact_trace(node, signals, 1.0), want, "reference")
    got = stl.robustness("(x >= 0) U (y >= 0)", signals, dt=1.0, at="all")
    assert_trace_equal(got, want, "robustness")


# ----------------------------------------------------------------------------- random


@settings(max_examples=examples(200))
@given(scenarios(max_n=8))
def test_reference_fast_equals_slow(sc):
    """Two independent codings of the definitions in the reference agree."""
    np.testing.assert_array_equal(sc.expected, exact_trace_slow(sc.node, sc.signals, sc.dt))


def _check_against_reference(sc, parsed: bool, more: list[dict]) -> None:
    phi = stl.parse_formula(sc.text) if parsed else sc.text
    expected = sc.expected
    got = stl.robustness(phi, sc.signals, dt=sc.dt, at="all")
    assert_trace_equal(got, expected, f"robustness({sc.text!r}, at='all')")
    start = stl.robustness(phi, sc.signals, dt=sc.dt)
    assert_trace_equal(np.asarray(float(start)), expected[0], f"robustness({sc.text!r}) at t=0")
    # more traces of the same length: the compiled function is reused, so these are cheap
    for i, signals in enumerate(more):
        got = stl.robustness(phi, signals, dt=sc.dt, at="all")
        want = exact_trace(sc.node, signals, sc.dt)
        assert_trace_equal(got, want, f"robustness({sc.text!r}, at='all') on trace {i}")


@settings(max_examples=examples(40))
@given(sc=scenarios(), parsed=st.booleans(), data=st.data())
def test_exact_trace_matches_reference(sc, parsed, data):
    more = [data.draw(traces(sc.n), label=f"trace {i}") for i in range(3)]
    _check_against_reference(sc, parsed, more)


@settings(max_examples=examples(30))
@given(sc=scenarios(max_depth=2, temporal_top=True), parsed=st.booleans(), data=st.data())
def test_exact_temporal_operator_matches_reference(sc, parsed, data):
    """Small formulas with a temporal operator on top (quick to compile: many of them)."""
    more = [data.draw(traces(sc.n), label=f"trace {i}") for i in range(5)]
    _check_against_reference(sc, parsed, more)


@settings(max_examples=examples(10))
@given(
    sc=scenarios(max_depth=2),
    order=st.permutations(SIGNALS),
    smoothing=st.sampled_from((None, None, 10.0, 1000.0)),
    extra=st.integers(1, 3),
    data=st.data(),
)
def test_compiled_jit_and_vmap_match_eager(sc, order, smoothing, extra, data):
    """compile_formula (columns in the order given) under jit and vmap gives eager numbers."""
    order = list(order)
    kwargs = {} if smoothing is None else {"smoothing": smoothing}
    phi = stl.parse_formula(sc.text)
    batch = [sc.signals] + [data.draw(traces(sc.n), label=f"trace {i}") for i in range(extra)]
    xs = np.stack([stack(tr, order) for tr in batch])  # (B, N, 3)

    eager = np.stack(
        [np.asarray(stl.robustness(phi, tr, dt=sc.dt, at="all", **kwargs)) for tr in batch]
    )
    if smoothing is None:
        for tr, row in zip(batch, eager):
            assert_trace_equal(row, exact_trace(sc.node, tr, sc.dt), "eager vs reference")

    f_all = stl.compile_formula(phi, signals=order, dt=sc.dt, at="all", **kwargs)
    f_start = stl.compile_formula(phi, signals=order, dt=sc.dt, at="start", **kwargs)

    jitted = np.asarray(jax.jit(f_all)(xs[0]))
    assert_trace_equal(jitted, eager[0], "jit(compile_formula(at='all'))")
    mapped = np.asarray(jax.jit(jax.vmap(f_all))(xs))
    assert_trace_equal(mapped, eager, "jit(vmap(compile_formula(at='all')))")
    mapped_start = np.asarray(jax.jit(jax.vmap(f_start))(xs))
    assert mapped_start.shape == (len(batch),), f"vmap of at='start': {mapped_start.shape}"
    assert_trace_equal(mapped_start, eager[:, 0], "jit(vmap(compile_formula(at='start')))")


def test_compiled_eager_call_and_start_shape():
    """Without jit, compile_formula's functions are plain JAX functions too."""
    signals = _sig(x=[0, 3, 1, 2, 5], y=[1, 1, -1, 2, 0], z=[0, 0, 0, 0, 0])
    order = ["y", "x", "z"]
    xs = stack(signals, order)
    phi = stl.parse_formula("(F[1, 2] (x >= 0)) and (y > -0.5)")
    want = np.minimum(np.array([3.0, 2.0, 5.0, 5.0, 5.0]), np.array([1.5, 1.5, -0.5, 2.5, 0.5]))
    f_all = stl.compile_formula(phi, signals=order, dt=1.0, at="all")
    assert_trace_equal(f_all(xs), want, "compile_formula(at='all')")
    f_start = stl.compile_formula(phi, signals=order, dt=1.0, at="start")
    start = np.asarray(f_start(xs))
    assert start.shape == (), f"at='start' should give a scalar, got shape {start.shape}"
    assert_trace_equal(start, want[0], "compile_formula(at='start')")


@settings(max_examples=examples(40))
@given(data=st.data(), seed=st.randoms(use_true_random=False))
def test_alias_spellings_agree(data, seed):
    """The same formula rendered with two random choices of keyword aliases: same trace."""
    dt = data.draw(st.sampled_from((1.0, 0.5)), label="dt")
    node = data.draw(formulas(dt, max_depth=3), label="formula")
    n = data.draw(st.integers(1, 12), label="n")
    signals = data.draw(traces(n), label="signals")
    text_a = to_text(node)  # canonical spellings
    text_b = to_text(node, seed)
    got_a = stl.robustness(text_a, signals, dt=dt, at="all")
    got_b = stl.robustness(text_b, signals, dt=dt, at="all")
    assert_trace_equal(got_b, got_a, f"{text_b!r} vs {text_a!r}")
    assert_trace_equal(got_a, exact_trace(node, signals, dt), f"{text_a!r} vs reference")
