"""The mixed-integer baseline on small missions whose optimum is known or brute-forced."""

from __future__ import annotations

import itertools
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

pytest.importorskip("highspy")

from stlcg_cli.errors import SpecError
from stlcg_cli.mip import solve_mip
from stlcg_cli.mission.loader import load_mission, parse_mission
from stlcg_cli.mission.simulate import robustness_fn
from stlcg_cli.mission.spaces import exogenous_space
from stlcg_cli.planning import plan, settings_for
from tests.helpers import REACH_AVOID

LINE = """
name: line
dynamics: {model: single-integrator}
time: {horizon: 2.0, dt: 0.5}
spec: "SPEC"
design:
  kind: open-loop
  input_bounds: {vx: [-1.0, 1.5], vy: [-1, 1]}
exogenous:
  initial_state: {px: [-0.1, 0.1]}
"""


def line(spec: str):
    return parse_mission(LINE.replace("SPEC", spec), "line.yaml")


@pytest.mark.parametrize("spec, optimum", [
    ("F (px >= 2)", 1.0),                       # full speed for 4 steps: px = 3
    ("G (px <= 1.2) and F (px >= 1)", 0.1),     # hover at px = 1.1
    ("F[0, 1] (px >= 1)", 0.5),                 # by t = 1 s: px <= 1.5
    ("G[1, 2] (abs(px - 0.5) <= 0.4)", 0.4),    # sit at 0.5 from t = 1 s
    ("(px <= 0.5) U (py >= 1)", 0.5),           # py needs 2 steps; px held at 0
])
def test_the_optimum_of_known_problems(spec, optimum):
    mission = line(spec)
    nominal = exogenous_space(mission).nominal[None]
    solved = solve_mip(mission, nominal, time_limit=30, feasibility_tolerance=1e-9)
    report = solved.report
    assert report.status == "optimal"
    assert report.claimed_rho == pytest.approx(optimum, abs=1e-6)
    assert report.resimulated_rho[0] == pytest.approx(optimum, abs=1e-6)


# Reach a disc at (2, 0) within 3 s while keeping 0.4 m from a post at (1, 0) that stands on
# the straight line there: the plan has to go round it.


@pytest.fixture(scope="module")
def reach_avoid():
    return parse_mission(REACH_AVOID, "mini.yaml")


@pytest.fixture(scope="module")
def brute_force_best(reach_avoid):
    """The best exact robustness over a 9-point grid of each of the 6 inputs (531441 plans)."""
    rho = robustness_fn(reach_avoid)
    grid = np.linspace(-1, 1, 9)
    plans = np.array(list(itertools.product(grid, repeat=6))).reshape(-1, 3, 2)
    chi = jnp.zeros(2)
    values = jax.jit(jax.vmap(lambda u: rho({"u": u}, chi)))(jnp.asarray(plans))
    return float(jnp.max(values))


def test_reach_avoid_mip_beats_brute_force_and_is_sound(reach_avoid, brute_force_best):
    chi = np.zeros((1, 2))
    solved = solve_mip(reach_avoid, chi, time_limit=60, facets=32, feasibility_tolerance=1e-9)
    report = solved.report
    assert report.status == "optimal"
    exact = report.resimulated_rho[0]
    # sound: the MILP's robustness is a lower bound of the plan's exact robustness ...
    assert exact >= report.claimed_rho - 1e-6
    # ... and no worse than the polygons' error: |goal| and |post| stay below 3 m here
    slack = 3.0 * (1 / math.cos(math.pi / 32) - math.cos(math.pi / 32))
    assert exact - report.claimed_rho <= slack
    # optimal over continuous inputs: at least the best of the grid, up to the polygons
    assert report.claimed_rho >= brute_force_best - slack
    assert exact >= brute_force_best - slack
    assert brute_force_best > 0  # the grid holds a satisfying plan: the test has teeth


def test_coarser_polygons_stay_sound(reach_avoid):
    solved = solve_mip(reach_avoid, np.zeros((1, 2)), time_limit=60, facets=6)
    assert solved.report.status == "optimal"
    assert solved.report.resimulated_rho[0] >= solved.report.claimed_rho - 1e-6


def test_robust_to_every_example_it_is_given(reach_avoid):
    examples = np.array([[-0.05, -0.05], [0.05, 0.05], [0.05, -0.05]])
    solved = solve_mip(reach_avoid, examples, time_limit=60, facets=16)
    report = solved.report
    assert report.examples == 3
    assert min(report.resimulated_rho) >= report.claimed_rho - 1e-6
    assert report.binary > 0 and report.continuous > 0 and report.constraints > 0


def test_tracking_design_with_a_fixed_gain():
    text = """
name: tracking
dynamics: {model: double-integrator-2d}
time: {horizon: 3.0, dt: 0.5}
spec: "F (px >= 1) and G (abs(py) <= 0.2)"
design:
  kind: tracking
  bounds: [-2, 2]
  init: {K: [[1, 0, 1, 0], [0, 1, 0, 1]]}
exogenous:
  initial_state: {px: [-0.1, 0.1], py: [-0.1, 0.1]}
"""
    mission = parse_mission(text, "tracking.yaml")
    solved = solve_mip(mission, np.zeros((1, 2)), time_limit=30, feasibility_tolerance=1e-9)
    report = solved.report
    assert report.status == "optimal"
    assert np.array_equal(solved.theta["K"], [[1, 0, 1, 0], [0, 1, 0, 1]])
    assert report.resimulated_rho[0] == pytest.approx(report.claimed_rho, abs=1e-6)
    assert report.claimed_rho > 0
    # another gain gives another plan, with its own exact robustness
    other = solve_mip(mission, np.zeros((1, 2)), gain=np.zeros((2, 4)), time_limit=30,
                      feasibility_tolerance=1e-9)
    assert np.array_equal(other.theta["K"], np.zeros((2, 4)))
    assert other.report.resimulated_rho[0] == pytest.approx(other.report.claimed_rho, abs=1e-6)


def test_the_time_limit_is_honoured():
    mission = load_mission("specs/satellite-mission-2.yaml")
    nominal = exogenous_space(mission).nominal[None]
    solved = solve_mip(mission, nominal, time_limit=2.0)
    report = solved.report
    assert report.status in ("time-limit-feasible", "time-limit-no-solution")
    assert report.solver_seconds < 2.0 + 3.0
    assert report.binary > 2000  # the size the paper reports for mission 2 is 2806


def test_a_cpu_limit_stops_the_search_as_the_time_limit_does():
    mission = load_mission("specs/satellite-mission-2.yaml")
    nominal = exogenous_space(mission).nominal[None]
    solved = solve_mip(mission, nominal, time_limit=120.0, cpu_limit=1e-6)
    report = solved.report
    # stopped at HiGHS's first look at the clock, long before the wall-clock limit, and
    # labelled as a time limit (not as a user's interrupt)
    assert report.status in ("time-limit-feasible", "time-limit-no-solution")
    assert report.solver_seconds < 60.0


def test_a_floor_on_the_robustness_cuts_off_only_what_lies_below_it(reach_avoid):
    free = solve_mip(reach_avoid, np.zeros((1, 2)), time_limit=30).report
    assert free.status == "optimal"
    above = solve_mip(reach_avoid, np.zeros((1, 2)), time_limit=30,
                      floor=free.claimed_rho + 0.05).report
    assert above.status == "infeasible" and not above.has_solution
    below = solve_mip(reach_avoid, np.zeros((1, 2)), time_limit=30,
                      floor=free.claimed_rho - 0.05).report
    assert below.status == "optimal"
    assert below.claimed_rho == pytest.approx(free.claimed_rho, abs=1e-6)


def test_nonlinear_models_and_predicates_are_refused():
    with pytest.raises(SpecError, match=r"linear dynamics.*'dubins'"):
        solve_mip(load_mission("specs/turtlebot-loiter.yaml"), np.zeros((1, 3)))
    mission = line("F (sin(px) >= 0.5)")
    with pytest.raises(SpecError, match=r"sin\(\) of a signal") as err:
        solve_mip(mission, np.zeros((1, 1)))
    assert err.value.line == 1 and err.value.column == 4


def test_planner_judges_the_mip_plan_with_the_falsifier(reach_avoid):
    settings = settings_for(reach_avoid, {"method": "mip", "mip_time_limit": 30.0,
                                          "adversary_budget": 64, "adversary_restarts": 4,
                                          "adversary_iterations": 20})
    result = plan(reach_avoid, settings, seed=1)
    assert result.mip is not None and result.mip.has_solution
    assert result.status in ("robust", "not-robust")
    assert (result.status == "robust") == (result.worst.rho > 0)
    # the nominal plan is tuned to the nominal start only: the adversary does at least as well
    assert result.worst.rho <= result.mip.resimulated_rho[0] + 1e-9


def test_quadratic_costs_enter_the_objective_by_tangents(reach_avoid):
    from stlcg_cli.mission.loader import parse_mission as parse
    from stlcg_cli.problem import make_problem

    text = reach_avoid.text
    costly = parse(text.rstrip() + "\ncost:\n  input_weights: {vx: 0.05, vy: 0.05}\n",
                   "costly.yaml")
    problem = make_problem(costly, 100.0)
    chi = problem.chi.nominal
    free = solve_mip(reach_avoid, chi[None], time_limit=30)
    paid = solve_mip(costly, chi[None], time_limit=30)
    assert paid.report.has_solution and 0 < paid.report.quadratic_error < 0.01

    def cost(theta):
        th = {k: jnp.asarray(v) for k, v in theta.items()}
        return float(jnp.sum(problem.quadratic(th, jnp.asarray(chi))))

    # the weighted inputs are minimised: below the unweighted plan's, still satisfying
    assert cost(paid.theta) < 0.8 * cost(free.theta)
    assert paid.report.claimed_rho > 0
