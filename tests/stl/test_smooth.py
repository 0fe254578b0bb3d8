"""Smooth robustness: within the documented error bound of the exact reference at every t,
converging to it as k grows, free of NaN values and NaN gradients, and with gradients that
match central finite differences (float64)."""

from __future__ import annotations

import functools
import itertools
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import stlcg_cli as stl
from tests.stl.reference import exact_trace, to_text
from tests.stl.strategies import (
    GRID,
    SIGNALS,
    examples,
    formulas,
    random_trace,
    scenarios,
    stack,
    traces,
)

KS = (1.0, 10.0, 100.0, 1000.0)
SLACK = 1e-9  # float64 rounding on top of the bound


def smooth_trace(text_or_phi, signals, dt, k) -> np.ndarray:
    out = np.asarray(stl.robustness(text_or_phi, signals, dt=dt, smoothing=k, at="all"))
    assert out.shape == (len(next(iter(signals.values()))),)
    return out


def check_within_bound(smooth, exact, bound, what: str) -> None:
    """|smooth - exact| <= bound wherever the exact robustness is finite."""
    assert not np.isnan(smooth).any(), f"{what}: NaN in smooth robustness {smooth}"
    finite = np.isfinite(exact)
    err = np.abs(smooth[finite] - exact[finite])
    limit = bound * (1 + SLACK) + SLACK
    if err.size and not (err <= limit).all():
        t = int(np.flatnonzero(finite)[np.argmax(err)])
        raise AssertionError(
            f"{what}: |smooth - exact| = {err.max():.6g} > bound {bound:.6g} at t = {t} "
            f"(smooth {smooth[t]!r}, exact {exact[t]!r})"
        )


# ----------------------------------------------------------------------------- the bound


@settings(max_examples=examples(22))
@given(sc=scenarios(), k=st.sampled_from(KS), parsed=st.booleans(), data=st.data())
def test_smooth_within_error_bound(sc, k, parsed, data):
    phi = stl.parse_formula(sc.text)
    bound = stl.smoothing_error_bound(phi, n_samples=sc.n, dt=sc.dt, smoothing=k)
    assert isinstance(bound, float) and bound >= 0 and math.isfinite(bound), bound
    smooth = smooth_trace(phi if parsed else sc.text, sc.signals, sc.dt, k)
    check_within_bound(smooth, sc.expected, bound, f"{sc.text!r}, k={k}")
    # more traces of the same length (the compiled function is reused): one all-ties
    tied = {s: np.full(sc.n, data.draw(st.sampled_from(GRID), label=s)) for s in SIGNALS}
    for i, signals in enumerate([tied] + [data.draw(traces(sc.n)) for _ in range(2)]):
        smooth = smooth_trace(phi, signals, sc.dt, k)
        exact = exact_trace(sc.node, signals, sc.dt)
        check_within_bound(smooth, exact, bound, f"{sc.text!r}, k={k}, trace {i}")


@settings(max_examples=examples(12))
@given(sc=scenarios(max_n=10), k=st.sampled_from(KS))
def test_smooth_is_infinite_exactly_where_exact_is(sc, k):
    """Where the exact robustness is +-inf (true/false, empty past windows) the error can only
    stay within a finite bound if the smooth value is the same infinity."""
    exact = sc.expected
    smooth = smooth_trace(sc.text, sc.signals, sc.dt, k)
    inf = ~np.isfinite(exact)
    np.testing.assert_array_equal(
        smooth[inf], exact[inf], err_msg=f"{sc.text!r}, k={k}: smooth vs exact where infinite"
    )
    assert np.isfinite(smooth[~inf]).all(), f"{sc.text!r}, k={k}: smooth {smooth}"


# long traces: error must not pile up step by step along the trace

# fmt: off
LONG = [
    ("(x >= 0) U (y <= 0)", ("U", None,
                             ("pred", ("sig", "x"), ">=", ("num", 0.0)),
                             ("pred", ("sig", "y"), "<=", ("num", 0.0)))),
    ("G[0, 5] (F[0, 2] (x > 0.5))", ("G", (0.0, 5.0),
                                     ("F", (0.0, 2.0), ("pred", ("sig", "x"), ">", ("num", 0.5))))),
    ("((x > 0) U (y > 0)) U (z > 0)", ("U", None,
                                       ("U", None,
                                        ("pred", ("sig", "x"), ">", ("num", 0.0)),
                                        ("pred", ("sig", "y"), ">", ("num", 0.0))),
                                       ("pred", ("sig", "z"), ">", ("num", 0.0)))),
    ("(x >= -1) S ((y <= 1) U[0, 3] (z > 0.5))", ("S", None,
                                                 ("pred", ("sig", "x"), ">=",
                                                  ("neg", ("num", 1.0))),
                                                 ("U", (0.0, 3.0),
                                                  ("pred", ("sig", "y"), "<=", ("num", 1.0)),
                                                  ("pred", ("sig", "z"), ">", ("num", 0.5))))),
    ("H ((x > 0) R (O[0, 1] (y < 0.5)))", ("H", None,
                                           ("R", None,
                                            ("pred", ("sig", "x"), ">", ("num", 0.0)),
                                            ("O", (0.0, 1.0),
                                             ("pred", ("sig", "y"), "<", ("num", 0.5)))))),
]
# fmt: on
LONG_N = 2000
LONG_DT = 0.1


_EXACT_CACHE: dict[tuple[str, str], np.ndarray] = {}


def _long_exact(text: str, node: tuple, name: str, signals: dict) -> np.ndarray:
    if (text, name) not in _EXACT_CACHE:
        _EXACT_CACHE[text, name] = exact_trace(node, signals, LONG_DT)
    return _EXACT_CACHE[text, name]


@functools.lru_cache(maxsize=1)
def _long_traces() -> list[tuple[str, dict[str, np.ndarray]]]:
    n = LONG_N
    rng = np.random.default_rng(1234)
    t = np.arange(n) * LONG_DT
    return [
        # ties everywhere: the worst case for soft max/min (every window is all-equal)
        ("constant", {"x": np.full(n, 1.0), "y": np.full(n, 1.0), "z": np.full(n, -1.0)}),
        # many ties, piecewise constant on a coarse grid
        ("quantised", {s: np.round(rng.uniform(-2, 2, n) * 2) / 2 for s in SIGNALS}),
        # smooth waves
        ("waves", {"x": np.sin(t), "y": np.cos(0.7 * t), "z": np.sin(0.3 * t + 1)}),
    ]


LONG_CASES = [(text, node, 1000.0) for text, node in LONG] + [
    (text, node, 10.0) for text, node in LONG[:3:2]
]


@pytest.mark.parametrize(
    ("text", "node", "k"), LONG_CASES, ids=[f"{t}-k={k:g}" for t, _, k in LONG_CASES]
)
def test_long_trace_within_bound_and_not_accumulating(text, node, k):
    phi = stl.parse_formula(text)
    bound = stl.smoothing_error_bound(phi, n_samples=LONG_N, dt=LONG_DT, smoothing=k)
    for name, signals in _long_traces():
        exact = _long_exact(text, node, name, signals)
        smooth = smooth_trace(phi, signals, LONG_DT, k)
        check_within_bound(smooth, exact, bound, f"{text!r}, {name} trace, N={LONG_N}, k={k}")
        if k >= 1000:
            # a log(window)/k error per soft operator is < 0.01 here; an error that grows by
            # ~log(2)/k at every step of a recursion would reach ~1.4 by t = 0
            finite = np.isfinite(exact)
            err = np.abs(smooth - exact)[finite].max()
            assert err < 0.1, (
                f"{text!r}, {name} trace, N={LONG_N}, k={k}: max error {err:.4g} "
                "(smoothing error accumulates along the trace?)"
            )


# ----------------------------------------------------------------------------- convergence


@settings(max_examples=examples(12))
@given(sc=scenarios(max_depth=3))
def test_smooth_converges_to_exact(sc):
    exact = sc.expected
    finite = np.isfinite(exact)
    smooth = smooth_trace(sc.text, sc.signals, sc.dt, 1e4)
    err = np.abs(smooth[finite] - exact[finite])
    assert err.size == 0 or err.max() < 0.01, f"{sc.text!r}: k=1e4 still off by {err.max()}"
    phi = stl.parse_formula(sc.text)
    bounds = [
        stl.smoothing_error_bound(phi, n_samples=sc.n, dt=sc.dt, smoothing=k)
        for k in (1.0, 10.0, 100.0, 1e3, 1e4, 1e8)
    ]
    assert all(b2 <= b1 * (1 + 1e-12) for b1, b2 in itertools.pairwise(bounds)), (
        f"{sc.text!r}: bound should not grow with k: {bounds}"
    )
    assert bounds[-1] < 1e-3, f"{sc.text!r}: bound does not go to 0 as k grows: {bounds}"


# ----------------------------------------------------------------------------- NaN freedom

NAN_CASES = [
    "true",
    "false",
    "(x >= 0) and true",
    "(true) U (y <= 0.5)",
    "(x > 0) U (false)",
    "(false) R (x > 0.2)",
    "O[2, 3] (x >= 0)",
    "(O[1, 2] (x >= 0)) or (y <= 1)",
    "(H[1, 2] (x > 0)) and (y <= 1)",
    "(x > 0) S[2, 4] (y > 0)",
    "(H[1, 2] (x > 0)) U (false or (y < 0.5))",
    "G ((O[3, inf] (x >= 0)) -> (y >= 0))",
    "(true) S (x > 0)",
    "(x > 0) iff (O[5, 6] (y > 0))",
    "not (H[4, 5] (z > 0))",
]
# the ones whose whole-trace jacobian is checked too (each costs a compile)
NAN_JACOBIAN_CASES = {
    "(x >= 0) and true",
    "O[2, 3] (x >= 0)",
}


def _compiled(text: str, dt: float, k: float, at: str):
    phi = stl.parse_formula(text)
    return stl.compile_formula(phi, signals=list(SIGNALS), dt=dt, smoothing=k, at=at)


def _finite_inputs_ok(text: str, n: int, k: float, seed: int, jacobian: bool) -> None:
    dt = 1.0
    signals = random_trace(seed, n)
    xs = jnp.asarray(stack(signals, SIGNALS))
    values = smooth_trace(text, signals, dt, k)
    assert not np.isnan(values).any(), f"{text!r}, n={n}, k={k}: NaN value {values}"
    value, g = jax.jit(jax.value_and_grad(_compiled(text, dt, k, "start")))(xs)
    assert not np.isnan(value), f"{text!r}, n={n}, k={k}: NaN value at t=0"
    g = np.asarray(g)
    assert g.shape == xs.shape
    assert np.isfinite(g).all(), f"{text!r}, n={n}, k={k}: gradient at t=0 {g}"
    if jacobian:
        jac = np.asarray(jax.jit(jax.jacrev(_compiled(text, dt, k, "all")))(xs))
        assert jac.shape == (n, *xs.shape)
        assert np.isfinite(jac).all(), f"{text!r}, n={n}, k={k}: jacobian of the trace {jac}"


@pytest.mark.parametrize("text", NAN_CASES)
def test_no_nan_values_or_gradients_special_cases(text):
    _finite_inputs_ok(text, n=4, k=10.0, seed=0, jacobian=text in NAN_JACOBIAN_CASES)


def test_no_nan_gradients_single_sample_and_large_k():
    for text in ("(x > 0) S[1, 2] (O[1, 1] (y > 0))", "(true) U (G[0, 3] (x > 0))"):
        _finite_inputs_ok(text, n=1, k=1000.0, seed=1, jacobian=True)


@settings(max_examples=examples(10))
@given(
    node=formulas(1.0, max_depth=3),
    n=st.integers(1, 6),
    k=st.sampled_from((1.0, 10.0, 100.0, 1000.0)),
    seed=st.integers(0, 2**31 - 1),
    tied=st.booleans(),
)
def test_no_nan_values_or_gradients_random(node, n, k, seed, tied):
    text = to_text(node, seed)
    signals = random_trace(seed, n)
    if tied:  # exact ties between samples and signals, and values on predicate thresholds
        signals = {s: np.round(v * 2) / 2 for s, v in signals.items()}
    xs = jnp.asarray(stack(signals, SIGNALS))
    value, g = jax.jit(jax.value_and_grad(_compiled(text, 1.0, k, "start")))(xs)
    assert not np.isnan(value), f"{text!r}, k={k}, signals={signals}: NaN value"
    g = np.asarray(g)
    assert np.isfinite(g).all(), f"{text!r}, k={k}, signals={signals}: gradient {g}"


# ----------------------------------------------------------------------------- gradients


@settings(max_examples=examples(10))
@given(
    data=st.data(),
    k=st.sampled_from((5.0, 10.0)),
    n=st.integers(1, 10),
    seed=st.integers(0, 2**31 - 1),
)
def test_gradient_matches_finite_differences(data, k, n, seed):
    """jax.grad of the smooth robustness at t = 0 against central differences along a few
    random directions and, for short traces, every coordinate (continuous random inputs: no
    ties)."""
    dt = data.draw(st.sampled_from((1.0, 0.5)), label="dt")
    node = data.draw(formulas(dt, max_depth=3, constants=False), label="formula")
    signals = random_trace(seed, n)
    assume(np.isfinite(exact_trace(node, signals, dt)[0]))  # an empty past window at t = 0
    text = to_text(node, seed)
    xs = stack(signals, SIGNALS)
    value_and_grad = jax.jit(jax.value_and_grad(_compiled(text, dt, k, "start")))
    value, grad = value_and_grad(xs)
    assert math.isfinite(float(value))
    grad = np.asarray(grad)
    eps = 1e-6

    def fd(direction: np.ndarray) -> float:
        plus = float(value_and_grad(xs + eps * direction)[0])
        minus = float(value_and_grad(xs - eps * direction)[0])
        return (plus - minus) / (2 * eps)

    rng = np.random.default_rng(seed)
    directions = [rng.standard_normal(xs.shape) for _ in range(3)]
    if n <= 4:
        for i in range(xs.shape[0]):
            for j in range(xs.shape[1]):
                e = np.zeros(xs.shape)
                e[i, j] = 1.0
                directions.append(e)
    for d in directions:
        want = fd(d)
        got = float(np.sum(grad * d))
        assert math.isclose(got, want, rel_tol=1e-4, abs_tol=1e-6), (
            f"{text!r}, dt={dt}, k={k}, x={xs.tolist()}: grad.d = {got!r}, "
            f"finite difference {want!r}"
        )
