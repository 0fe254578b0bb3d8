"""How far inside its bounds the MIP seed keeps each hard constraint: the soft margin's error
plus the most the exogenous box can move the constrained value (checked by simulation)."""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np

from stlcg_cli.mission.loader import parse_mission
from stlcg_cli.mission.spaces import design_space
from stlcg_cli.problem import make_problem
from stlcg_cli.search import SearchSettings
from stlcg_cli.search._mip_seed import _seed_slack

# the start sits at the arena's centre: both sides of the two-sided margin tie there
CENTRE = """
name: centre
dynamics: {model: double-integrator-2d, params: {mass: 1.0}}
time: {horizon: 4.0, dt: 1.0}
spec: "F (px >= 6)"
constraints:
  arena_x: {expr: px, bounds: [0, 10]}
  arena_y: {expr: py, bounds: [0, 4]}
initial_state: {vx: 0, vy: 0}
design:
  kind: open-loop
  input_bounds: {ux: [-0.5, 0.5], uy: [-0.5, 0.5]}
exogenous:
  initial_state: {px: [4.9, 5.1], py: [0.97, 1.03]}
"""


def test_the_slack_covers_the_start_box_even_where_the_margin_ties():
    mission = parse_mission(CENTRE, "centre.yaml")
    problem = make_problem(mission, 50.0)
    theta0 = {k: jnp.asarray(v) for k, v in design_space(mission).init.items()}
    settings = SearchSettings(smoothing=50.0)
    slack = _seed_slack(problem, theta0, settings)
    soft = math.log(2 * (mission.steps + 1)) / settings.smoothing
    # the box moves px by up to 0.1 and py by up to 0.03 at every step (open loop)
    np.testing.assert_allclose(slack[0], soft + 0.1, atol=1e-6)
    np.testing.assert_allclose(slack[1], soft + 0.03, atol=1e-6)
    # by simulation: the margin at the box's corners falls by exactly that much below nominal
    nominal = jnp.asarray(problem.chi.nominal)
    base = np.asarray(problem.constraint_traces(theta0, nominal))
    for chi in ([4.9, 0.97], [5.1, 1.03], [4.9, 1.03], [5.1, 0.97]):
        traces = np.asarray(problem.constraint_traces(theta0, jnp.asarray(chi)))
        assert np.all(base - traces <= slack - soft + 1e-6)
