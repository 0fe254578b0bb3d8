"""Strict until (stlpy's until) against its definition, on random traces.

stlpy (``STLFormula.until``) writes ``phi U[a, b] psi`` as the disjunction over t' in
[a, b] of "psi at t' and phi at every step of [a, t')": phi is not needed at t' itself, nor
before a. ``phi Us[a, b] psi`` must give exactly that, evaluated here by brute force from the
definition at t = 0 (windows inside the trace, as stlpy's programs are).
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import stlcg_cli as stl
from stlcg_cli.stl.numpy_eval import robustness_trace
from tests.stl.strategies import examples, traces


def stlpy_until(phi: np.ndarray, psi: np.ndarray, a: int, b: int) -> float:
    best = -np.inf
    for t_prime in range(a, b + 1):
        before = phi[a:t_prime]
        value = min(psi[t_prime], before.min() if before.size else np.inf)
        best = max(best, value)
    return float(best)


@settings(max_examples=examples(200), deadline=None)
@given(trace=traces(12, ("x", "y")), a=st.integers(0, 5), length=st.integers(0, 6),
       long_form=st.booleans())
def test_strict_until_is_stlpys_until(trace, a, length, long_form):
    b = a + length
    keyword = "strict_until" if long_form else "Us"
    formula = stl.parse_formula(f"(x - 0.3 >= 0) {keyword}[{a}, {b}] (y - 0.5 >= 0)")
    got = robustness_trace(formula, trace, 1.0)[0]
    want = stlpy_until(trace["x"] - 0.3, trace["y"] - 0.5, a, b)
    assert got == want


@settings(max_examples=examples(60), deadline=None)
@given(trace=traces(10, ("x", "y")))
def test_unbounded_strict_until_reads_to_the_end(trace):
    formula = stl.parse_formula("x >= 0 Us y >= 0")
    got = robustness_trace(formula, trace, 1.0)[0]
    assert got == stlpy_until(trace["x"], trace["y"], 0, 9)


def test_it_differs_from_the_non_strict_until_where_phi_fails_at_the_switch():
    trace = {"x": np.array([1.0, 1.0, -1.0]), "y": np.array([-1.0, -1.0, 1.0])}
    strict = robustness_trace(stl.parse_formula("x >= 0 Us y >= 0"), trace, 1.0)[0]
    loose = robustness_trace(stl.parse_formula("x >= 0 U y >= 0"), trace, 1.0)[0]
    assert strict == 1.0 and loose == -1.0
