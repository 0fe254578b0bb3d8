"""Upper bounds on the robustness any design reaches, and the infeasible status they give.

Soundness is checked against designs drawn at random and against the planner's own plans:
no design's exact robustness at the start a bound was proven at may exceed it.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import jax
import jax.numpy as jnp
import jsonschema
import numpy as np
import pytest

from stlcg_cli.bench.families import generate
from stlcg_cli.judging import plan_document
from stlcg_cli.mip import milp_bound, surrogate_stretch
from stlcg_cli.mission.loader import parse_mission
from stlcg_cli.mission.simulate import initial_theta
from stlcg_cli.planning import plan, settings_for
from stlcg_cli.problem import interval_bound, make_problem
from stlcg_cli.stl import ast
from stlcg_cli.stl.regions import BoxRegion, PolygonRegion
from stlcg_cli.verdicts import PlanStatus

REPO = Path(__file__).resolve().parents[2]

MISSION = """
name: blocked
dynamics: {{model: double-integrator-2d, params: {{mass: 1.0}}}}
time: {{horizon: {T}, dt: 1.0}}
regions:
  goal: {{box: {{px: [7, 8], py: [8, 9]}}}}
  wall: {{box: {{px: [3, 5], py: [4, 6]}}}}
  disc: {{ball: {{center: {{px: 6, py: 3}}, radius: 1}}}}
formulas:
  reach: "F inside(goal)"
  avoid: "G (outside(wall) and outside(disc))"
spec: "reach and avoid"
constraints:
  arena_x: {{expr: px, bounds: [0, 10]}}
  arena_y: {{expr: py, bounds: [0, 10]}}
initial_state: {{vx: 0, vy: 0}}
design: {{kind: open-loop, input_bounds: {{ux: [-1, 1], uy: [-1, 1]}}}}
exogenous:
  initial_state: {{px: [{x0}, {x1}], py: [{y0}, {y1}]}}
planner: {{method: cg, smoothing: 100, max_rounds: 3, starts: 4, inner_iterations: 150}}
"""


def mission(T: int = 10, start: tuple[float, float] = (1.0, 2.0), half: float = 0.1):
    x, y = start
    return parse_mission(MISSION.format(T=float(T), x0=x - half, x1=x + half, y0=y - half,
                                        y1=y + half))


def random_designs(m, n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    shape = initial_theta(m, jnp.float64)["u"].shape
    return [{"u": jnp.asarray(rng.uniform(-1, 1, shape))} for _ in range(n)]


def chi_at(m, bound) -> np.ndarray:
    problem = make_problem(m, 100.0)
    if bound.start is None:
        return problem.chi.nominal
    return np.asarray(bound.start, float)


def test_a_start_inside_an_obstacle_is_infeasible_at_once():
    m = mission(start=(4.0, 5.0))
    bound = interval_bound(m)
    assert bound.proves_infeasible
    assert bound.where == "every start in the box"
    assert "inside 'wall' at t = 0 s" in bound.blocking and "'avoid'" in bound.blocking
    assert bound.seconds < 1.0


def test_a_box_that_only_partly_overlaps_an_obstacle_is_blocked_at_a_corner():
    m = mission(start=(2.95, 3.95), half=0.1)  # the corner (3.05, 4.05) is inside the wall
    bound = interval_bound(m)
    assert bound.proves_infeasible
    assert bound.start == pytest.approx((3.05, 4.05))
    assert "(px = 3.05, py = 4.05)" in bound.blocking


@pytest.mark.parametrize("start", [(1.0, 2.0), (6.0, 1.5), (9.0, 9.0)])
def test_the_interval_bound_holds_every_design(start):
    m = mission(start=start)
    bound = interval_bound(m)
    problem = make_problem(m, 100.0)
    chi = jnp.asarray(chi_at(m, bound))
    rho = jax.jit(problem.rho_exact)
    for theta in random_designs(m, 20):
        assert float(rho(theta, chi)) <= bound.value + 1e-9


@pytest.mark.parametrize("T", [4, 10])
def test_the_milp_bound_holds_every_design_and_the_planners_plan(T):
    m = mission(T=T)
    bound = milp_bound(m, time_limit=30)
    assert bound is not None and bound.method == "milp"
    problem = make_problem(m, 100.0)
    chi = jnp.asarray(problem.chi.nominal)
    rho = jax.jit(problem.rho_exact)
    for theta in random_designs(m, 20, seed=T):
        assert float(rho(theta, chi)) <= bound.value + 1e-6
    result = plan(m, settings_for(m), seed=0)
    theta = {k: jnp.asarray(v) for k, v in result.theta.items()}
    assert float(rho(theta, chi)) <= bound.value + 1e-6


def test_a_goal_out_of_reach_is_proven_infeasible_by_the_milp():
    # 4 s from rest at |u| <= 1 covers at most 8 m per axis: the goal is not reachable
    m = mission(T=3)
    assert not interval_bound(m).proves_infeasible
    bound = milp_bound(m, time_limit=30)
    assert bound is not None and bound.proves_infeasible


def test_a_robustness_just_below_zero_is_proven_at_once():
    # held-out stepping stones 108: the MILP's optimum lies just below zero, so its dual bound
    # crossed zero only after 262 s of HiGHS; with the cut at FLOOR presolve proves it
    m = parse_mission(generate("stepping-stones", 108), "stones-108.yaml")
    assert not interval_bound(m).proves_infeasible
    bound = milp_bound(m, time_limit=30)
    assert bound is not None and bound.proves_infeasible
    assert "at or above" in bound.detail


def test_the_planner_reports_infeasible_with_its_proof(tmp_path):
    m = mission(start=(4.0, 5.0))
    result = plan(m, settings_for(m), seed=0)
    assert result.status == PlanStatus.INFEASIBLE
    assert result.bound is not None and result.bound.proves_infeasible
    assert result.history == []
    assert any("no plan exists" in n and "'wall'" in n for n in result.notes)
    doc = plan_document(result)
    schema = json.loads((REPO / "stlcg_cli" / "schemas" / "plan.schema.json").read_text())
    jsonschema.validate(json.loads(json.dumps(doc, allow_nan=False)), schema)
    assert doc["status"] == "infeasible" and doc["upper_bound"]["infeasible"] is True


def test_a_plan_that_exists_keeps_its_status_and_records_the_bound():
    m = mission()
    result = plan(m, settings_for(m), seed=0)
    assert result.status == PlanStatus.ROBUST
    assert result.bound is not None and not result.bound.proves_infeasible
    assert result.worst.rho <= result.bound.value + 1e-9


def test_surrogate_stretch_bounds_the_distance_outside():
    rng = np.random.default_rng(1)
    regions = [BoxRegion((("px", 0.0, 2.0), ("py", 0.0, 1.0))),
               BoxRegion((("px", 0.0, 1.0), ("py", 0.0, 1.0), ("pz", 0.0, 1.0))),
               PolygonRegion(("px", "py"), ((0.0, 0.0), (3.0, 0.0), (0.2, 1.0)))]
    from stlcg_cli.stl.numpy_eval import _Evaluator  # the exact expression evaluator

    for region in regions:
        names = list(region.names) if hasattr(region, "names") else list(region.over)
        points = rng.uniform(-3, 5, (4000, len(names)))
        index = {n: i for i, n in enumerate(names)}
        ev = _Evaluator(points, index, 1.0, None, None)
        distance = -ev.expression(region.signed_distance())
        surrogate = -ev.expression(region.affine_surrogate())
        outside = distance > 0
        kappa = region.surrogate_stretch()
        assert np.all(distance[outside] <= kappa * surrogate[outside] + 1e-9)
        # and it is needed: some point comes within 10 % of it
        assert np.max(distance[outside] / surrogate[outside]) > 0.9 * kappa


def test_the_missions_stretch_is_its_worst_regions():
    m = mission()
    assert surrogate_stretch(m) == pytest.approx(math.sqrt(2))
    assert isinstance(m.spec, ast.And)
