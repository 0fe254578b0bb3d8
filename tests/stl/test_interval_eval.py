"""Robustness bounds from signal intervals hold every trace inside the intervals.

Random formulas over every operator, a random box of traces (each sample of each signal in
[lo, hi]), and traces drawn inside the box: the brute-force reference's robustness of each
drawn trace lies within the bounds at every sample. A box of zero width gives the exact
robustness itself.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import stlcg_cli as stl
from stlcg_cli.stl import ast
from stlcg_cli.stl.interval_eval import IntervalEvaluator
from stlcg_cli.stl.numpy_eval import robustness_trace
from tests.stl.reference import exact_trace, to_text
from tests.stl.strategies import SIGNALS, examples, formulas, traces


def evaluator(lo: dict, hi: dict, n: int, dt: float) -> IntervalEvaluator:
    leaves = {s: (np.asarray(lo[s], float), np.asarray(hi[s], float)) for s in SIGNALS}
    return IntervalEvaluator(leaves, {}, n, dt)


@settings(max_examples=examples(120), deadline=None)
@given(node=formulas(1.0, 3), centre=traces(8), widths=traces(8, lo=0.0, hi=1.0),
       seed=st.integers(0, 2**31 - 1))
def test_bounds_hold_every_trace_in_the_box(node, centre, widths, seed):
    lo = {s: centre[s] - widths[s] for s in SIGNALS}
    hi = {s: centre[s] + widths[s] for s in SIGNALS}
    formula = stl.parse_formula(to_text(node, None))
    low, high = evaluator(lo, hi, 8, 1.0).formula(formula)
    rng = np.random.default_rng(seed)
    for _ in range(8):
        sample = {s: rng.uniform(lo[s], hi[s]) for s in SIGNALS}
        # corners of the box too: where a monotone bound is attained
        if rng.random() < 0.3:
            sample = {s: np.where(rng.random(8) < 0.5, lo[s], hi[s]) for s in SIGNALS}
        exact = exact_trace(node, sample, 1.0)
        finite = ~np.isnan(exact)
        assert np.all(low[finite] <= exact[finite] + 1e-9), (to_text(node, None), exact, low)
        assert np.all(exact[finite] <= high[finite] + 1e-9), (to_text(node, None), exact, high)


@settings(max_examples=examples(60), deadline=None)
@given(node=formulas(0.5, 3), trace=traces(10))
def test_a_box_of_zero_width_gives_the_exact_robustness(node, trace):
    formula = stl.parse_formula(to_text(node, None))
    low, high = evaluator(trace, trace, 10, 0.5).formula(formula)
    exact = exact_trace(node, trace, 0.5)
    finite = ~np.isnan(exact)
    np.testing.assert_allclose(low[finite], exact[finite], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(high[finite], exact[finite], rtol=1e-12, atol=1e-12)


def test_functions_are_bounded_soundly():
    n = 200
    rng = np.random.default_rng(0)
    lo = {"x": rng.uniform(-3, 3, n), "y": rng.uniform(0.1, 3, n), "z": rng.uniform(-3, 3, n)}
    hi = {s: lo[s] + rng.uniform(0, 2, n) for s in SIGNALS}
    ev = evaluator(lo, hi, n, 1.0)
    for text in ("abs(x) - 1 >= 0", "norm(x, z) <= 2", "x * z >= 0.5", "x / y >= 0",
                 "sqrt(y) >= 1", "exp(x) <= 3", "log(y) >= 0", "sin(x) + cos(z) >= 0",
                 "min(x, z) >= max(y, 1)", "x ^ 2 >= z ^ 3", "y ^ 0.5 >= 1"):
        node = stl.parse_formula(text)
        assert isinstance(node, ast.Predicate)
        low, high = ev.formula(node)
        for _ in range(20):
            sample = {s: rng.uniform(lo[s], hi[s]) for s in SIGNALS}
            exact = robustness_trace(node, sample, 1.0)
            finite = ~np.isnan(exact)
            assert np.all(low[finite] <= exact[finite] + 1e-9), text
            assert np.all(exact[finite] <= high[finite] + 1e-9), text
