"""Hard constraints, actuator saturation and quadratic costs, against NumPy references."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from stlcg_cli.errors import SpecError
from stlcg_cli.mission.loader import parse_mission
from stlcg_cli.mission.simulate import initial_theta, rollout_fn, simulate
from stlcg_cli.planning import plan, settings_for
from stlcg_cli.problem import Falsifier, FalsifySettings, make_problem

# A kinematic point must end (and stay) within 0.3 of (1, 0) from any start in a box of
# half-width 0.05. Unconstrained, the best open-loop plan ends centred on px = 1, so px reaches
# 1.05 for the px0 = +0.05 start; the arena constraint px <= 0.95 forces the plan to end near
# px = 0.9, where the spec still holds with a margin of about 0.14 (not capped at the
# constraint's margin, as 'G px <= 0.95' inside the spec would be).
FREE = """
name: small-free
dynamics: {model: single-integrator}
time: {horizon: 2.0, dt: 0.25}
signals: {d: "norm(px - 1, py)"}
spec: "F (G (d <= 0.3))"
design:
  kind: open-loop
  input_bounds: {vx: [-1.5, 1.5], vy: [-1.5, 1.5]}
  init: {u: [0.0, 0.0]}
exogenous:
  initial_state: {px: [-0.05, 0.05], py: [-0.05, 0.05]}
planner:
  {initial_examples: 4, max_rounds: 6, smoothing: 200, inner_iterations: 300,
   objective: soft-worst}
"""
ARENA = "constraints:\n  arena: {expr: px, bounds: [null, 0.95]}\n"
CONSTRAINED = FREE.replace("small-free", "small-arena") + ARENA
FAST = {"adversary_budget": 64, "adversary_restarts": 4, "adversary_iterations": 30}


@pytest.fixture(scope="module")
def free_plan():
    m = parse_mission(FREE, "free.yaml")
    return plan(m, settings_for(m, FAST), 0)


@pytest.fixture(scope="module")
def constrained():
    return parse_mission(CONSTRAINED, "arena.yaml")


@pytest.fixture(scope="module")
def constrained_plan(constrained):
    return plan(constrained, settings_for(constrained, FAST), 0)


def brute_force_max_px(mission, theta) -> float:
    """max over the 4 corners and a grid of starts of max_k px_k (the plan is open-loop, so
    px_k = px0 + dt * sum u)."""
    grid = np.linspace(-0.05, 0.05, 5)
    chis = np.array([[a, b] for a in grid for b in grid])
    states = simulate(mission, {k: jnp.asarray(v) for k, v in theta.items()}, chis)["states"]
    return float(states[:, :, 0].max())


def test_the_unconstrained_optimum_violates_the_arena(free_plan, constrained):
    assert free_plan.status == "robust"
    assert brute_force_max_px(constrained, free_plan.theta) > 0.95 + 0.02


def test_the_planner_enforces_the_constraint(constrained_plan, constrained):
    result = constrained_plan
    assert result.status == "robust"
    assert brute_force_max_px(constrained, result.theta) <= 0.95
    w = result.worst
    assert w.constraint_names == ("arena",) and w.constraint_margins[0] >= 0
    # the spec's robustness is not capped by the constraint's margin
    assert w.rho > 0.1 > 10 * w.constraint_margins[0]
    assert w.rho <= 0.3 - 0.05 + 1e-9  # cannot beat the geometry


def test_the_falsifier_finds_the_constraint_violation(free_plan, constrained):
    problem = make_problem(constrained, 200.0)
    theta = {k: jnp.asarray(v) for k, v in free_plan.theta.items()}
    found = Falsifier(problem, FalsifySettings(budget=64, restarts=4, iterations=20))(
        theta, np.random.default_rng(3))
    assert found.rho > 0 and not found.robust and not found.constraints_hold
    # NumPy reference: px_k = px0 + dt * cumsum(u); worst at px0 = 0.05
    u = np.asarray(free_plan.theta["u"])[:, 0]
    px = 0.05 + 0.25 * np.concatenate([[0.0], np.cumsum(u)])
    assert found.constraint_margins[0] == pytest.approx(0.95 - px.max(), abs=1e-9)
    assert found.constraint_chis[0][0] == pytest.approx(0.05)
    assert found.constraint_steps[0] == int(np.argmax(px))
    assert np.array_equal(found.violating_chi(), found.constraint_chis[0])


def test_with_many_constraints_the_lowest_are_searched_and_every_one_is_reported(free_plan):
    # eight constraints, restarts 4 with one search each: four are searched (those of lowest
    # sampled margin, the arena among them); the others still get their worst margin
    loose = "".join(f"  loose{i}: {{expr: px, bounds: [null, {10 + i}]}}\n" for i in range(7))
    mission = parse_mission(CONSTRAINED + loose, "many.yaml")
    problem = make_problem(mission, 200.0)
    theta = {k: jnp.asarray(v) for k, v in free_plan.theta.items()}
    falsifier = Falsifier(problem, FalsifySettings(budget=64, restarts=4, iterations=20,
                                                   constraint_restarts=1))
    found = falsifier(theta, np.random.default_rng(3))
    assert falsifier._starts == 4 + 4
    u = np.asarray(free_plan.theta["u"])[:, 0]
    top = (0.05 + 0.25 * np.concatenate([[0.0], np.cumsum(u)])).max()
    expected = [0.95 - top] + [10 + i - top for i in range(7)]
    np.testing.assert_allclose(found.constraint_margins, expected, atol=1e-9)
    assert not found.constraints_hold and found.constraint_names[0] == "arena"


def test_constraint_margins_match_numpy_exact_and_smooth():
    text = FREE + ("constraints:\n  band: {expr: 'px + 2 * py', bounds: [-0.1, 0.4], "
                   "window: [0.5, 1.5]}\n  low: {expr: 'abs(vx)', bounds: [null, 0.3]}\n")
    m = parse_mission(text, "m.yaml")
    problem = make_problem(m, 50.0)
    rng = np.random.default_rng(0)
    theta = {"u": jnp.asarray(rng.uniform(-1, 1, (8, 2)))}
    chi = jnp.asarray([0.03, -0.02])
    table = np.asarray(rollout_fn(m)(theta, chi).table)
    px, py, vx = table[:, 0], table[:, 1], table[:, 2]
    band = np.minimum(px + 2 * py + 0.1, 0.4 - (px + 2 * py))[2:7]
    low = (0.3 - np.abs(vx))
    exact = np.asarray(problem.constraints_exact(theta, chi))
    np.testing.assert_allclose(exact, [band.min(), low.min()], atol=1e-12)
    smooth = np.asarray(problem.constraints_smooth(theta, chi))
    reference = [-np.log(np.sum(np.exp(-50 * band))) / 50, -np.log(np.sum(np.exp(-50 * low))) / 50]
    np.testing.assert_allclose(smooth, reference, atol=1e-12)
    assert np.all(smooth <= exact) and np.all(exact - smooth <= np.log([5, 9]) / 50 + 1e-12)
    traces = np.asarray(problem.constraint_traces(theta, chi))
    assert np.all(np.isinf(traces[0, :2])) and np.all(np.isinf(traces[0, 7:]))


def test_quadratic_cost_terms_match_numpy():
    text = FREE + ("cost:\n  effort_weight: 0.5\n  state_weights: {px: 0.1, py: 0.2}\n"
                   "  state_targets: {px: 1.0}\n  input_weights: {vx: 0.01, vy: 0.03}\n"
                   "  terminal_weights: {px: 2.0}\n")
    m = parse_mission(text, "m.yaml")
    problem = make_problem(m, 200.0)
    rng = np.random.default_rng(1)
    theta = {"u": jnp.asarray(rng.uniform(-1, 1, (8, 2)))}
    chi = jnp.asarray([0.01, 0.04])
    r = rollout_fn(m)(theta, chi)
    x, u = np.asarray(r.states), np.asarray(r.inputs)
    dt = 0.25
    state = dt * np.sum(0.1 * (x[:-1, 0] - 1.0) ** 2 + 0.2 * x[:-1, 1] ** 2)
    control = dt * np.sum(0.01 * u[:-1, 0] ** 2 + 0.03 * u[:-1, 1] ** 2)
    terminal = 2.0 * (x[-1, 0] - 1.0) ** 2
    np.testing.assert_allclose(np.asarray(problem.quadratic(theta, chi)),
                               [state, control, terminal], rtol=1e-12)
    effort = dt * np.sum(np.abs(u[:-1]))
    rho = float(problem.rho_smooth(theta, chi))
    assert float(problem.cost(theta, chi)) == pytest.approx(
        -rho + 0.5 * effort + state + control + terminal, rel=1e-12)


def test_a_constraint_no_start_can_meet_is_refused_before_planning():
    text = FREE + "constraints:\n  start: {expr: 'px + 1', bounds: [1.2, null]}\n"
    m = parse_mission(text, "m.yaml")
    with pytest.raises(SpecError, match="violated at t = 0 by every admissible start") as info:
        plan(m, settings_for(m, FAST), 0)
    assert info.value.line == text.splitlines().index("  start: {expr: 'px + 1', bounds: "
                                                      "[1.2, null]}") + 1
    # a window that starts later is not refused
    later = FREE + "constraints:\n  start: {expr: 'px', bounds: [0.2, null], window: [1, 2]}\n"
    from stlcg_cli.planning import check_initial_feasibility

    check_initial_feasibility(parse_mission(later, "m.yaml"))


SATURATED = """
name: saturated
dynamics: {model: double-integrator-2d}
time: {horizon: 2.0, dt: 0.25}
spec: "F (px >= 1)"
design:
  kind: tracking
  bounds: [-10, 10]
  actuator_limits: {ux: [-0.5, 0.5], uy: [null, 0.2]}
  init: {K: [[4, 0, 2, 0], [0, 4, 0, 2]], u_ref: [1, -3], x_ref: [1, 1, 0, 0]}
exogenous:
  initial_state: {px: [-0.1, 0.1], py: [-0.1, 0.1]}
"""


def test_saturation_inside_the_loop_matches_a_numpy_loop():
    m = parse_mission(SATURATED, "s.yaml")
    theta = initial_theta(m, jnp.float64)
    chi = jnp.asarray([0.05, -0.08])
    r = rollout_fn(m)(theta, chi)
    A, B, _ = (np.asarray(v) for v in m.model.linear({k: jnp.asarray(v) for k, v in
                                                     m.params.items()}, 0.25))
    K = np.asarray(theta["K"])
    x = np.array([0.05, -0.08, 0.0, 0.0])
    lo, hi = np.array([-0.5, -np.inf]), np.array([0.5, 0.2])
    for k in range(9):
        u = np.clip(np.array([1.0, -3.0]) - K @ (x - np.array([1.0, 1, 0, 0])), lo, hi)
        np.testing.assert_allclose(np.asarray(r.states[k]), x, atol=1e-12)
        np.testing.assert_allclose(np.asarray(r.inputs[k]), u, atol=1e-12)
        x = A @ x + B @ u
    assert np.all(np.asarray(r.inputs)[:, 0] <= 0.5) and np.all(np.asarray(r.inputs)[:, 1] <= 0.2)
    # the gradient through a saturated input leaks (not jnp.clip's zero)
    g = jax.grad(lambda t: rollout_fn(m)(t, chi).states[-1, 0])(theta)
    assert float(jnp.abs(g["u_ref"]).sum()) > 0


def test_saturated_loops_are_certified_by_the_interval_engine_soundly():
    from stlcg_cli.certify import certify_plan

    m = parse_mission(SATURATED + "constraints:\n  lane: {expr: py, bounds: [-0.5, 0.5]}\n",
                      "s.yaml")
    theta = initial_theta(m, jnp.float64)
    result = certify_plan(m, theta, time_limit=60.0, max_boxes=200, falsify=False)
    assert result.method == "interval"
    rng = np.random.default_rng(0)
    chis = rng.uniform([-0.1, -0.1], [0.1, 0.1], (200, 2))
    sim = simulate(m, theta, chis)
    assert result.lower <= sim["robustness"].min() + 1e-12
    (lane,) = result.constraints
    assert lane.lower <= sim["constraints"][:, 0].min() + 1e-12
    assert lane.upper >= lane.lower


def test_limits_that_never_bind_keep_the_affine_engine():
    from stlcg_cli.certify import BoxBounder

    wide = SATURATED.replace("{ux: [-0.5, 0.5], uy: [null, 0.2]}",
                             "{ux: [-50, 50], uy: [null, 50]}")
    m = parse_mission(wide, "s.yaml")
    theta = initial_theta(m, jnp.float64)
    engine, _ = BoxBounder(m).prepare(theta)
    assert engine == "affine"
    # limits that bind over part of the box fall back to the interval engine
    m = parse_mission(wide.replace("uy: [null, 50]", "uy: [null, 1.2]"), "s.yaml")
    uy = simulate(m, theta, np.array([[-0.1, -0.1], [0.1, 0.1]]))["inputs"][:, :, 1]
    assert uy.max() >= 1.2 - 1e-12  # it does bind somewhere
    engine, _ = BoxBounder(m).prepare(theta)
    assert engine == "interval"
