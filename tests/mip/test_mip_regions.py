"""Regions in the mixed-integer baseline and in certify: sound lower bounds of the signed
distances, a small box mission planned with the MILP and its plan certified."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("highspy")

from stlcg_cli.certify import CERTIFIED, certify_plan
from stlcg_cli.mip import solve_mip
from stlcg_cli.mission.loader import parse_mission
from stlcg_cli.mission.simulate import simulate
from stlcg_cli.mission.spaces import exogenous_space
from stlcg_cli.stl.compile import robustness
from stlcg_cli.stl.parser import parse_formula
from tests.helpers import pinned_encoder, solve_top

REGIONS = {
    "box": {"box": {"x": [-0.5, 1.0], "y": [0.0, 0.8]}},
    "ball": {"ball": {"center": {"x": 0.3, "y": -0.2}, "radius": 0.7}},
    "half": {"halfspace": {"normal": {"x": 1, "y": -2}, "offset": 0.5}},
    "poly": {"polygon": {"over": ["x", "y"],
                         "vertices": [[-1, -1], [1, -0.5], [1.2, 1], [-0.5, 1.5]]}},
}
FACETS = 16
#: Each norm polygon errs by at most this factor (one level: 2-D norms only here).
FACTOR = 1 / math.cos(math.pi / FACETS)


@pytest.mark.parametrize("name", list(REGIONS))
@pytest.mark.parametrize("test", ["inside", "outside"])
def test_encoded_region_distances_are_sound_and_close(name, test):
    rng = np.random.default_rng(len(name) + len(test))
    n = 10
    signals = {"x": rng.uniform(-2, 2, n), "y": rng.uniform(-2, 2, n)}
    spec = parse_formula(f"{test}({name})", regions=REGIONS)
    exact = robustness(spec, signals, 1.0, at="all")
    for k in range(n):
        milp, enc = pinned_encoder(signals, 1.0, facets=FACETS)
        got = solve_top(milp, enc.encode(spec)[k])
        assert got <= exact[k] + 1e-6  # a lower bound of the robustness ...
        # ... within the polygons' error of the norms' sizes (< 4 here)
        assert got >= exact[k] - 4 * (FACTOR - 1 / FACTOR) - 1e-6


def test_affine_regions_are_encoded_exactly():
    rng = np.random.default_rng(7)
    signals = {"x": rng.uniform(-2, 2, 6), "y": rng.uniform(-2, 2, 6)}
    for text in ("inside(half)", "outside(half)"):
        spec = parse_formula(text, regions=REGIONS)
        exact = robustness(spec, signals, 1.0, at="all")
        for k in range(6):
            milp, enc = pinned_encoder(signals, 1.0)
            assert solve_top(milp, enc.encode(spec)[k]) == pytest.approx(exact[k], abs=1e-6)
    # inside a box: exact wherever the point is inside (the norm of the excesses is 0 there)
    spec = parse_formula("inside(box)", regions=REGIONS)
    inner = {"x": np.array([0.0, 0.9, -0.4]), "y": np.array([0.4, 0.1, 0.7])}
    exact = robustness(spec, inner, 1.0, at="all")
    assert np.all(exact > 0)
    for k in range(3):
        milp, enc = pinned_encoder(inner, 1.0)
        assert solve_top(milp, enc.encode(spec)[k]) == pytest.approx(exact[k], abs=1e-6)


# Reach the goal box within 3 s, never entering either obstacle (a box on the straight line
# and a disc), written with a group and forall.
BOXES = """
name: boxes
dynamics: {model: single-integrator}
time: {horizon: 3.0, dt: 1.0}
regions:
  goal: {box: {px: [2.0, 2.6], py: [-0.3, 0.3]}}
  block: {box: {px: [0.7, 1.3], py: [-0.5, 0.5]}}
  post: {ball: {center: {px: 1.0, py: -1.2}, radius: 0.4}}
groups:
  obstacles: [block, post]
spec: "F inside(goal) and forall o in obstacles: G outside(o)"
design:
  kind: open-loop
  input_bounds: {vx: [-1, 1], vy: [-1, 1]}
exogenous:
  initial_state: {px: [-0.05, 0.05], py: [-0.05, 0.05]}
"""


@pytest.fixture(scope="module")
def boxes_plan():
    mission = parse_mission(BOXES, "boxes.yaml")
    nominal = exogenous_space(mission).nominal[None]
    solved = solve_mip(mission, nominal, time_limit=30, facets=FACETS,
                       feasibility_tolerance=1e-9)
    return mission, solved


def test_a_box_mission_plans_with_the_mip(boxes_plan):
    _, solved = boxes_plan
    report = solved.report
    assert report.status == "optimal"
    exact = report.resimulated_rho[0]
    assert exact >= report.claimed_rho - 1e-6  # sound
    assert report.claimed_rho > 0.2  # and it found a way round the block
    # optimal up to the norm polygons: no plan does better than the exact robustness bound
    # 0.3 (the goal's half-height) and the claim is within their error of the exact value
    assert exact <= 0.3 + 1e-9
    assert exact - report.claimed_rho <= 2 * (FACTOR - 1 / FACTOR)


def test_certify_accepts_the_mip_plan(boxes_plan):
    _, solved = boxes_plan
    # the box parts only (the disc is a plain norm, certify's long-tested case): compiling
    # certify's bounds dominates the time, about 10 s per region here
    spec = "F inside(goal) and G outside(block)"
    boxes = parse_mission(BOXES.replace(
        "F inside(goal) and forall o in obstacles: G outside(o)", spec), "boxes.yaml")
    assert boxes.spec == parse_formula(spec, regions=boxes.regions)
    result = certify_plan(boxes, solved.theta, max_boxes=200, time_limit=60, falsify=False)
    nominal = exogenous_space(boxes).nominal[None]
    exact = float(simulate(boxes, solved.theta, nominal)["robustness"][0])
    assert result.verdict == CERTIFIED
    assert 0 < result.lower <= result.upper <= exact + 1e-9
    # a shift of the start by at most 0.05 per axis moves every distance by at most 0.071
    assert result.lower >= exact - 0.05 * math.sqrt(2) - 1e-6

