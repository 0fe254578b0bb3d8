"""The staged global step: coarse samples, tubes at full resolution, the box's worst case.

A robust plan's MILP value must hold everywhere in the box: the exact robustness at the
box's corners and at random starts is never below it. The coarse stage's factor divides
every bounded interval, and the plan the stages return is judged at full resolution.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from stlcg_cli.bench.families import generate
from stlcg_cli.mip import coarsening, solve_mip, solve_staged
from stlcg_cli.mission.loader import parse_mission
from stlcg_cli.problem import corners, make_problem

REACH = """
name: staged
dynamics: {{model: double-integrator-2d, params: {{mass: 1.0}}}}
time: {{horizon: {T}, dt: 1.0}}
regions:
  goal: {{box: {{px: [7, 8], py: [8, 9]}}}}
  wall: {{box: {{px: [3, 5], py: [4, 6]}}}}
formulas:
  reach: "F{window} inside(goal)"
  avoid: "G outside(wall)"
spec: "reach and avoid"
constraints:
  arena_x: {{expr: px, bounds: [0, 10]}}
  arena_y: {{expr: py, bounds: [0, 10]}}
  speed_x: {{expr: vx, bounds: [-1, 1]}}
  speed_y: {{expr: vy, bounds: [-1, 1]}}
initial_state: {{vx: 0, vy: 0}}
design: {{kind: open-loop, input_bounds: {{ux: [-0.5, 0.5], uy: [-0.5, 0.5]}}}}
exogenous:
  initial_state: {{px: [0.9, 1.1], py: [1.9, 2.1]}}
"""


def reach(T: int, window: str = ""):
    return parse_mission(REACH.format(T=float(T), window=window))


@pytest.mark.parametrize(("T", "window", "factor"), [
    (10, "", 1), (25, "", 1), (50, "", 2), (60, "", 2), (100, "", 4),
    (100, "[0, 95]", 5), (75, "[0, 45]", 3), (60, "[0, 45]", 1), (50, "[0, 47]", 1),
])
def test_the_coarse_factor_divides_every_bounded_interval(T, window, factor):
    assert coarsening(reach(T, window)) == factor


def test_either_or_at_a_long_horizon_coarsens_by_its_dwell():
    either = parse_mission(generate("either-or", None, horizon=100))
    assert coarsening(either) == 5


def worst_exact(m, theta, n: int = 200) -> float:
    problem = make_problem(m, 100.0)
    rng = np.random.default_rng(0)
    chis = np.vstack([corners(problem.chi, rng, 64), problem.chi.nominal[None],
                      rng.uniform(problem.chi.lower, problem.chi.upper,
                                  (n, problem.chi.size))])
    th = {k: jnp.asarray(v) for k, v in theta.items()}
    values = jax.jit(jax.vmap(problem.rho_exact, in_axes=(None, 0)))(th, jnp.asarray(chis))
    return float(jnp.min(values))


def test_a_robust_milps_value_holds_on_the_whole_box():
    m = reach(12)
    problem = make_problem(m, 100.0)
    solved = solve_mip(m, problem.chi.nominal[None], time_limit=60, surrogates=True,
                       ignore_quadratic=True, robust=True)
    claimed = solved.report.claimed_rho
    assert claimed > 0.05  # the box is +-0.1: robust planning is possible here
    assert worst_exact(m, solved.theta) >= claimed - 1e-6
    nominal = solve_mip(m, problem.chi.nominal[None], time_limit=60, surrogates=True,
                        ignore_quadratic=True)
    # the worst case over the box costs at least the box's half-width on every face margin
    assert claimed <= nominal.report.claimed_rho - 0.1 + 1e-6


def test_the_staged_solve_plans_a_long_horizon_at_full_resolution():
    m = reach(50)
    solved = solve_staged(m, make_problem(m, 100.0).chi.nominal, time_limit=30)
    kinds = [s.stage for s in solved.stages]
    assert kinds[0] == "coarse" and solved.stages[0].coarsen == 2 and "tube" in kinds
    assert solved.robust and solved.theta is not None and solved.claimed > 0
    assert solved.theta["u"].shape[0] == m.steps + 1 or solved.theta["u"].shape[0] == m.steps
    # the claimed value is the full-resolution one: it holds at every step, on the whole box
    assert worst_exact(m, solved.theta) >= solved.claimed - 1e-5  # HiGHS tolerances


def test_a_norm_under_the_box_falls_back_to_the_nominal_encoding():
    text = REACH.format(T=10.0, window="").replace(
        "wall: {box: {px: [3, 5], py: [4, 6]}}", "wall: {ball: {center: {px: 4, py: 5}, "
        "radius: 1}}")
    m = parse_mission(text)
    solved = solve_staged(m, make_problem(m, 100.0).chi.nominal, time_limit=30)
    assert not solved.robust and "a norm" in solved.why_nominal
    assert solved.theta is not None
