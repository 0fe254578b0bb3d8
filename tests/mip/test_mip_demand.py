"""The MILP encoding's economies: only the steps asked for, pair-mean bounds, and variable
boxes tightened by the hard constraints. Each is checked against the exact robustness (the
optimum must not move) and against what it is meant to save."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

pytest.importorskip("highspy")

from stlcg_cli.mip import UNUSED, Bounded, value_bounds
from stlcg_cli.mip._build import _Builder, solve_mip
from stlcg_cli.mission.loader import parse_mission
from stlcg_cli.mission.spaces import exogenous_space
from stlcg_cli.stl.parser import parse_formula
from tests.helpers import pinned_encoder, solve_top
from tests.stl.reference import exact_trace
from tests.stl.strategies import scenarios


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios(min_n=1, max_n=8, max_depth=3), st.booleans(), st.data())
def test_encoding_only_the_asked_steps_keeps_the_exact_robustness(scenario, negate, data):
    node = parse_formula(scenario.text)
    expected = exact_trace(scenario.node, scenario.signals, scenario.dt)
    t = data.draw(st.integers(0, scenario.n - 1))
    milp, enc = pinned_encoder(scenario.signals, scenario.dt)
    sign = -1 if negate else 1
    values = enc.encode(node, sign, steps=(t,))
    assert all(values[k] is UNUSED for k in range(scenario.n) if k != t)
    want = float(sign * expected[t])
    got = solve_top(milp, values[t])
    if math.isinf(want):
        assert got == want
    else:
        assert got == pytest.approx(want, abs=1e-6)


def test_eventually_at_t0_is_one_choice_among_the_steps():
    n = 12
    rng = np.random.default_rng(5)
    x = rng.uniform(-2, 2, n)
    spec = parse_formula("F (x >= 0.5)")
    milp_all, enc_all = pinned_encoder({"x": x}, 1.0)
    enc_all.encode(spec)
    milp_one, enc_one = pinned_encoder({"x": x}, 1.0)
    value = enc_one.encode(spec, steps=(0,))[0]
    # one binary per step, and they sum to 1 (a running max would chain n - 1 pairs)
    assert milp_one.num_binary == n
    assert solve_top(milp_one, value) == pytest.approx(np.max(x) - 0.5, abs=1e-6)
    assert solve_top(milp_all, enc_all.encode(spec)[0]) == pytest.approx(np.max(x) - 0.5,
                                                                         abs=1e-6)


def test_a_shared_subformula_asked_at_more_steps_is_chained():
    # G F phi asks F phi at every step: a running max (n - 1 binaries), not n windows
    n = 10
    x = np.linspace(-1, 1, n)
    milp, enc = pinned_encoder({"x": x}, 1.0)
    value = enc.encode(parse_formula("G F (x >= 0)"), steps=(0,))[0]
    assert milp.num_binary == n - 1
    assert solve_top(milp, value) == pytest.approx(1.0, abs=1e-6)  # min_t max_{s>=t} x_s


def test_steps_out_of_the_trace_are_refused():
    _, enc = pinned_encoder({"x": np.zeros(3)}, 1.0)
    with pytest.raises(ValueError):
        enc.encode(parse_formula("x >= 0"), steps=(3,))


def test_a_min_of_opposite_faces_is_bounded_by_half_the_width():
    milp, enc = pinned_encoder({"x": np.array([1.7])}, 1.0, box=10.0)
    x = enc.predicates.columns["x"][0]
    assert isinstance(x, Bounded)
    low, high = enc.values.bounded(x.expr - 1.0), enc.values.bounded(3.0 - x.expr)  # inside [1, 3]
    value = enc.values.vmin([(low,), (high,)])
    _, hi = value_bounds(value)
    assert hi == pytest.approx(1.0, abs=1e-6)  # not min(9, 13)
    assert solve_top(milp, value) == pytest.approx(min(1.7 - 1.0, 3.0 - 1.7), abs=1e-6)
    upper = enc.values.max_upper([enc.values.bounded(-low.expr), enc.values.bounded(-high.expr)])
    assert upper.lo == pytest.approx(-1.0, abs=1e-6)  # max(a, b) >= (a + b) / 2


ARENA = """
name: arena
dynamics: {model: double-integrator-2d, params: {mass: 1.0}}
time: {horizon: 12.0, dt: 1.0}
regions:
  goal: {box: {px: [3, 4], py: [0.5, 1.5]}}
spec: "F inside(goal)"
constraints:
  arena_x: {expr: px, bounds: [0, 5]}
  speed_x: {expr: vx, bounds: [-1, 1]}
initial_state: {px: 1, py: 1, vx: 0, vy: 0}
design:
  kind: open-loop
  input_bounds: {ux: [-0.5, 0.5], uy: [-0.5, 0.5]}
"""


def test_hard_constraints_tighten_the_variable_boxes_without_moving_the_optimum():
    mission = parse_mission(ARENA, "arena.yaml")
    chi = np.asarray(exogenous_space(mission).nominal, float)
    builder = _Builder(mission, None, 16)
    _, wide_hi = builder._column_bounds(chi)  # from the design box alone
    builder.example(chi)
    (x, _), = builder.traces
    lower, upper = np.asarray(builder.milp.lower), np.asarray(builder.milp.upper)
    px, vx = mission.model.states.index("px"), mission.model.states.index("vx")
    steps = range(1, mission.steps + 1)
    assert max(wide_hi[k, px] for k in steps) > 30  # 1 + 0.5 * 12^2 / 2 = 37 at the horizon
    for k in steps:
        assert 0.0 <= lower[x[k, px]] <= upper[x[k, px]] <= 5.0
        assert -1.0 <= lower[x[k, vx]] <= upper[x[k, vx]] <= 1.0
        # carried through the dynamics: px moves at most 1 m a step (|vx| <= 1, |ux| <= 0.5)
        assert upper[x[k, px]] <= 1.0 + 1.25 * k + 1e-6
    solved = solve_mip(mission, chi[None], time_limit=30, feasibility_tolerance=1e-9)
    assert solved.report.status == "optimal"
    assert solved.report.claimed_rho == pytest.approx(0.5, abs=1e-6)  # the goal's centre
    assert solved.report.resimulated_rho[0] == pytest.approx(0.5, abs=1e-5)
