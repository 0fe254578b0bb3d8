"""The MILP encoding of STL robustness against the exact semantics (HiGHS solves it)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

pytest.importorskip("highspy")

from stlcg_cli.mip import LinExpr, NotEncodableError
from stlcg_cli.stl.parser import parse_formula
from tests.helpers import pinned_encoder, solve_top
from tests.stl.reference import exact_trace
from tests.stl.strategies import scenarios


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios(min_n=1, max_n=9, max_depth=3), st.booleans(), st.data())
def test_encoding_optimum_is_the_exact_robustness(scenario, negate, data):
    node = parse_formula(scenario.text)
    expected = exact_trace(scenario.node, scenario.signals, scenario.dt)
    t = data.draw(st.integers(0, scenario.n - 1))
    milp, enc = pinned_encoder(scenario.signals, scenario.dt)
    sign = -1 if negate else 1
    got = solve_top(milp, enc.encode(node, sign)[t])
    want = float(sign * expected[t])
    if math.isinf(want):
        assert got == want
    else:
        assert got == pytest.approx(want, abs=1e-6)


def test_encoded_value_never_exceeds_the_robustness_at_any_binary_choice():
    # minimise instead: every feasible point of the encoding is a lower bound of rho
    rng = np.random.default_rng(3)
    spec = parse_formula("F[0, 3] (x >= 0.5) and ((y <= 1) U (x > 1)) or G (z >= 0)")
    from stlcg_cli.stl.compile import robustness

    for _ in range(5):
        signals = {s: rng.uniform(-2, 2, 7) for s in "xyz"}
        want = robustness(spec, signals, 1.0)
        milp, enc = pinned_encoder(signals, 1.0)
        value = enc.encode(spec)[0]
        r = milp.var()
        for b in value:
            milp.at_most(LinExpr.var(r) - b.expr)
        milp.constrain(LinExpr.var(r), lo=-50)
        # any feasible r is at most rho: the maximum is rho, and no point exceeds it
        milp.set_objective(LinExpr.var(r), maximize=True)
        sol = milp.solve(feasibility_tolerance=1e-9, relative_gap=1e-9)
        assert sol.values[r] <= want + 1e-6
        assert sol.values[r] == pytest.approx(want, abs=1e-6)


@pytest.mark.parametrize("facets", [8, 16, 32])
@pytest.mark.parametrize("dims", [1, 2, 3])
def test_norm_polygons_err_in_the_sound_direction_within_their_factor(facets, dims):
    rng = np.random.default_rng(facets + dims)
    names = ["a", "b", "c"][:dims]
    args = ", ".join(names)
    n = 12
    signals = {s: rng.uniform(-2, 2, n) for s in names}
    norm = np.sqrt(sum(signals[s] ** 2 for s in names))
    levels = max(dims - 1, 1) if dims > 1 else 0
    factor = math.cos(math.pi / facets) ** levels
    for rel, sign in (("<=", -1), (">=", 1)):
        spec = parse_formula(f"norm({args}) {rel} 0")
        for k in range(0, n, 3):
            milp, enc = pinned_encoder(signals, 1.0, facets=facets)
            got = solve_top(milp, enc.encode(spec)[k])
            exact = sign * norm[k]
            assert got <= exact + 1e-7  # sound: a lower bound of the margin
            if sign < 0:  # -||a|| approximated from below by -||a|| / factor
                assert got >= exact / factor - 1e-7
            else:  # ||a|| approximated from below by factor * ||a||
                assert got >= factor * exact - 1e-7


def test_abs_max_min_are_encoded_exactly():
    rng = np.random.default_rng(0)
    signals = {s: rng.uniform(-2, 2, 6) for s in "xy"}
    from stlcg_cli.stl.compile import robustness

    for text in ("abs(x) <= 1", "abs(x - y) >= 0.3", "max(x, y) >= 0.5", "min(x, y) <= 0",
                 "max(x, 2 * y) <= 1", "min(x, -y) >= -1", "2 * abs(x) - y >= 0"):
        spec = parse_formula(text)
        want = robustness(spec, signals, 1.0, at="all")
        for k in range(6):
            milp, enc = pinned_encoder(signals, 1.0)
            assert solve_top(milp, enc.encode(spec)[k]) == pytest.approx(want[k], abs=1e-6)


@pytest.mark.parametrize("text, why", [
    ("x * y >= 0", "two non-constant"),
    ("sin(x) >= 0", "sin() of a signal"),
    ("norm(max(x, y), y) <= 1", "non-affine argument"),
    ("sqrt(x) <= 1", "sqrt() of a signal"),
])
def test_nonlinear_predicates_are_refused_with_their_location(text, why):
    signals = {s: np.zeros(3) for s in "xy"}
    _milp, enc = pinned_encoder(signals, 1.0)
    enc.text = f"F ({text})"
    with pytest.raises(NotEncodableError) as err:
        enc.encode(parse_formula(enc.text))
    message = str(err.value)
    assert why in message
    assert "1:4" in message or "line 1" in message


def test_constants_fold_and_time_is_a_constant():
    signals = {"x": np.array([0.0, 1.0, 2.0])}
    milp, enc = pinned_encoder(signals, 0.5)
    spec = parse_formula("G (x >= 2 * t) and sqrt(4) <= 3")
    got = solve_top(milp, enc.encode(spec)[0])
    assert got == pytest.approx(0.0, abs=1e-7)


_OPERATORS = ["F{I} (x >= 0)", "G{I} (x >= 0)", "O{I} (x >= 0)", "H{I} (x >= 0)",
              "(x >= 0) U{I} (y >= 0)", "(x >= 0) R{I} (y >= 0)", "(x >= 0) S{I} (y >= 0)"]
_INTERVALS = ["", "[1, inf]", "[0, 2]", "[1, 3]", "[2, 2]", "[3, inf]", "[0, 9]"]


@pytest.mark.parametrize("template", _OPERATORS)
def test_every_temporal_operator_and_interval_at_every_step(template):
    from stlcg_cli.stl.compile import robustness

    rng = np.random.default_rng(len(template))
    for interval in _INTERVALS:
        spec = parse_formula(template.format(I=interval))
        for _ in range(2):
            signals = {s: rng.uniform(-2, 2, 6) for s in "xy"}
            want = robustness(spec, signals, 1.0, at="all")
            for sign in (1, -1):
                for t in range(6):
                    milp, enc = pinned_encoder(signals, 1.0)
                    got = solve_top(milp, enc.encode(spec, sign)[t])
                    assert got == pytest.approx(sign * want[t], abs=1e-6), (interval, t, sign)
