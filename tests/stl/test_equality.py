"""`a == b`: robustness -|a - b| in every consumer, and the zero-robustness-trap warning."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from stlcg_cli import SpecError, parse_formula
from stlcg_cli.stl.compile import compile_formula, robustness
from stlcg_cli.stl.traps import equality_predicates, formula_warnings
from tests.stl.reference import exact_trace, exact_trace_slow

X = ("sig", "x")
Y = ("sig", "y")


def test_exact_robustness_is_minus_the_distance():
    rng = np.random.default_rng(0)
    signals = {"x": rng.uniform(-2, 2, 40), "y": rng.uniform(-2, 2, 40)}
    for text, node in [
        ("x == y", ("pred", X, "==", Y)),
        ("F[0, 1] (x == 0.5)", ("F", (0.0, 1.0), ("pred", X, "==", ("num", 0.5)))),
        ("(x == y) U[0.5, 2] (y >= 1)",
         ("U", (0.5, 2.0), ("pred", X, "==", Y), ("pred", Y, ">=", ("num", 1.0)))),
        ("not (x == 1)", ("not", ("pred", X, "==", ("num", 1.0)))),
    ]:
        got = np.asarray(robustness(parse_formula(text), signals, 0.1, at="all"))
        want = exact_trace(node, signals, 0.1)
        np.testing.assert_allclose(got, want, atol=1e-12)
        np.testing.assert_allclose(want, exact_trace_slow(node, signals, 0.1), atol=1e-12)
    assert np.all(np.asarray(robustness(parse_formula("x == y"), signals, 0.1, at="all")) <= 0)


def test_equality_is_satisfied_only_with_robustness_zero():
    signals = {"x": np.array([1.0, 2.0]), "y": np.array([1.0, 0.0])}
    values = np.asarray(robustness(parse_formula("x == y"), signals, 1.0, at="all"))
    assert values.tolist() == [0.0, -2.0]


def test_smooth_equality_stays_within_the_error_bound_and_its_gradient_is_right():
    from stlcg_cli.stl.analysis import smoothing_error_bound

    phi = parse_formula("F[0, 2] (x == 0.3) and G (y <= 1)")
    rng = np.random.default_rng(1)
    X_ = jnp.asarray(rng.uniform(-1, 1, (30, 2)))
    k = 50.0
    exact = compile_formula(phi, ["x", "y"], 0.1)(X_)
    smooth_fn = compile_formula(phi, ["x", "y"], 0.1, smoothing=k)
    bound = smoothing_error_bound(phi, 30, 0.1, k)
    assert abs(float(smooth_fn(X_)) - float(exact)) <= bound + 1e-12
    grad = np.asarray(jax.grad(smooth_fn)(X_))
    eps = 1e-6
    for i, j in [(0, 0), (5, 0), (12, 1), (29, 1)]:
        step = np.zeros((30, 2))
        step[i, j] = eps
        fd = (float(smooth_fn(X_ + step)) - float(smooth_fn(X_ - step))) / (2 * eps)
        assert grad[i, j] == pytest.approx(fd, abs=1e-6)


def test_interval_bounds_of_an_equality_bracket_its_margin():
    from stlcg_cli.certify import margin_bounds
    from stlcg_cli.problem import ExpressionBounder

    rng = np.random.default_rng(2)
    n = 9
    lo_x, hi_x = rng.uniform(-1, 0.5, n), None
    hi_x = lo_x + rng.uniform(0, 1, n)
    leaves = {"x": (jnp.asarray(lo_x), jnp.asarray(hi_x))}
    pred = parse_formula("x == 0.2")
    lo, hi = (np.asarray(v) for v in margin_bounds(ExpressionBounder(leaves, {}, n), pred))
    samples = lo_x + rng.uniform(0, 1, (200, n)) * (hi_x - lo_x)
    margins = -np.abs(samples - 0.2)
    assert np.all(margins >= lo - 1e-12) and np.all(margins <= hi + 1e-12)
    # tight: the bounds are attained (at the ends, or 0 where the box straddles 0.2)
    np.testing.assert_allclose(lo, np.minimum(-np.abs(lo_x - 0.2), -np.abs(hi_x - 0.2)),
                               atol=1e-9)
    straddles = (lo_x <= 0.2) & (hi_x >= 0.2)
    np.testing.assert_allclose(hi[straddles], 0.0, atol=1e-9)


def test_the_mixed_integer_encoding_of_an_equality_is_exact():
    pytest.importorskip("highspy")
    from tests.helpers import pinned_encoder, solve_top

    rng = np.random.default_rng(3)
    signals = {s: rng.uniform(-2, 2, 5) for s in "xy"}
    for text in ("x == y", "not (x == 0.5)", "F[0, 2] (x == y)"):
        spec = parse_formula(text)
        want = np.asarray(robustness(spec, signals, 1.0, at="all"))
        for k in range(5):
            for sign in (1, -1):
                milp, enc = pinned_encoder(signals, 1.0)
                got = solve_top(milp, enc.encode(spec, sign)[k])
                assert got == pytest.approx(sign * want[k], abs=1e-6)


def test_warnings_name_each_equality_where_it_is():
    text = "F[0, 5] (x == 1) and\n  G (y - 2 == z + 1) and x <= 3"
    phi = parse_formula(text)
    assert [p.rel for p in equality_predicates(phi)] == ["==", "=="]
    warnings = formula_warnings(phi, text=text, source="spec.stl")
    assert [(w.line, w.column) for w in warnings] == [(1, 10), (2, 6)]
    assert all(isinstance(w, SpecError) for w in warnings)
    assert "zero-robustness trap" in warnings[0].message
    assert "'abs(x - 1) <= eps'" in warnings[0].message
    assert "'abs(y - 2 - (z + 1)) <= eps'" in warnings[1].message
    assert str(warnings[0]).startswith("spec.stl:1:10: ")
    assert formula_warnings(parse_formula("x <= 1 and y > 0")) == []


def test_not_equal_is_refused_with_a_reason():
    with pytest.raises(SpecError) as info:
        parse_formula("x != 1")
    assert (info.value.line, info.value.column) == (1, 3)
    assert "'abs(a - b) >= eps'" in info.value.message
    with pytest.raises(SpecError, match="relations are <, <=, >, >= and =="):
        parse_formula("x = 1")
