"""Smooth robustness with k as a runtime (traced) argument: one compiled program for every k,
the same values as the fixed-k compilation, within the same error bound of the exact
reference, and free of NaN values and gradients."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import stlcg_cli as stl
from stlcg_cli.stl.compile import compile_smooth_formula
from tests.stl.strategies import SIGNALS, examples, scenarios, stack

KS = (0.5, 10.0, 100.0, 1000.0)


@settings(max_examples=examples(6), deadline=None)
@given(sc=scenarios(max_n=12))
def test_traced_k_matches_fixed_k_and_the_bound(sc):
    phi = stl.parse_formula(sc.text)
    X = jnp.asarray(stack(sc.signals, SIGNALS))
    traced = jax.jit(compile_smooth_formula(phi, list(SIGNALS), sc.dt, at="all"))
    exact = sc.expected
    for k in KS:
        fixed = stl.compile_formula(phi, list(SIGNALS), sc.dt, smoothing=k, at="all")(X)
        got = np.asarray(traced(X, jnp.asarray(k)))
        want = np.asarray(fixed)
        assert not np.isnan(got).any()
        np.testing.assert_array_equal(np.isinf(got), np.isinf(want))
        finite = np.isfinite(want)
        np.testing.assert_allclose(got[finite], want[finite], rtol=1e-12, atol=1e-12)
        bound = stl.smoothing_error_bound(phi, n_samples=sc.n, dt=sc.dt, smoothing=k)
        ok = np.isfinite(exact)
        assert np.all(np.abs(got[ok] - exact[ok]) <= bound * (1 + 1e-9) + 1e-9)
    assert traced._cache_size() == 1  # every k ran in the same compiled program


@settings(max_examples=examples(5), deadline=None)
@given(sc=scenarios(max_n=8), k=st.sampled_from(KS))
def test_traced_k_gradients_are_finite_and_match_fixed_k(sc, k):
    phi = stl.parse_formula(sc.text)
    X = jnp.asarray(stack(sc.signals, SIGNALS))
    traced = compile_smooth_formula(phi, list(SIGNALS), sc.dt)
    fixed = stl.compile_formula(phi, list(SIGNALS), sc.dt, smoothing=k)
    g_traced, g_k = jax.grad(traced, argnums=(0, 1))(X, jnp.asarray(k))
    g_fixed = jax.grad(fixed)(X)
    assert np.isfinite(np.asarray(g_traced)).all() and np.isfinite(float(g_k))
    np.testing.assert_allclose(np.asarray(g_traced), np.asarray(g_fixed), rtol=1e-9, atol=1e-12)


def test_traced_k_rejects_bad_intervals_up_front():
    import pytest

    from stlcg_cli.errors import SpecError

    with pytest.raises(SpecError):
        compile_smooth_formula("F[0, 0.3] (x > 0)", ["x"], 0.25)
