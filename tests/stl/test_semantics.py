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
from tests.helpers import ATOL, RTOL, assert_trace_equal
from tests.stl.hand_cases import HAND, HAND_IDS, P_X, P_Y
from tests.stl.hand_cases import sig as _sig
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
