"""Affine closed loops: detection, and Phi and c reproducing the rollout exactly."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from stlcg_cli.certify import affine_loop, structurally_affine
from stlcg_cli.mission.loader import parse_mission
from stlcg_cli.mission.simulate import rollout_fn
from stlcg_cli.mission.spaces import exogenous_space
from tests.helpers import DUBINS_SHORT as DUBINS

TRACKING = """
name: di-tracking
dynamics: {model: double-integrator-2d}
time: {horizon: 1.0, dt: 0.2}
spec: "F (px >= 0.5)"
design:
  kind: tracking
  bounds: [-5, 5]
  init: {K: [[1, 0, 2, 0], [0, 1, 0, 2]]}
exogenous:
  initial_state: {px: [-0.1, 0.1], vy: [-0.2, 0.2]}
  disturbance: {wx: 0.05}
"""

WITH_PARAM = TRACKING.replace("  disturbance: {wx: 0.05}", "  params: {mass: [0.9, 1.1]}")


def test_tracking_loop_with_wind_is_affine_and_reproduced():
    mission = parse_mission(TRACKING, "t.yaml")
    space = exogenous_space(mission)
    assert space.size == 2 + 5  # px, vy and wx at each of the 5 steps
    rng = np.random.default_rng(0)
    theta = {"K": jnp.asarray(rng.uniform(0, 3, (2, 4))),
             "u_ref": jnp.asarray(rng.normal(size=(5, 2))),
             "x_ref": jnp.asarray(rng.normal(size=(5, 4)))}
    loop = affine_loop(mission, theta)
    assert loop is not None and loop.Phi.shape == (6, 4 + 2 + 1, space.size)
    chi = rng.uniform(space.lower, space.upper)
    table = np.asarray(rollout_fn(mission)(theta, jnp.asarray(chi)).table)
    predicted = loop.base0 + np.einsum("ncd,d->nc", loop.Phi, chi - loop.centre)
    assert np.all(np.abs(table - predicted) <= loop.err)
    assert loop.err.max() < 1e-6


def test_non_affine_loops_are_detected():
    assert not structurally_affine(parse_mission(DUBINS, "d.yaml"))
    assert not structurally_affine(parse_mission(WITH_PARAM, "p.yaml"))  # mass in chi
