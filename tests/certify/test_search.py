"""Branch and bound on small integrator missions: soundness against dense grids, the gap
shrinking with the budget, and the three verdicts."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from stlcg_cli.certify import CERTIFIED, INCONCLUSIVE, VIOLATED, Certifier, certify_plan
from stlcg_cli.mission.loader import parse_mission
from stlcg_cli.mission.simulate import robustness_fn
from stlcg_cli.mission.spaces import exogenous_space

# 2-D chi, open loop: a disjunction whose two sides are worst at opposite ends of the box,
# an avoid constraint on a norm and an until, so boxes must be split to prove anything.
PLANAR = """
name: planar
dynamics: {model: single-integrator}
time: {horizon: 1.0, dt: 0.25}
signals: {d: "norm(px - 0.4, py + 0.6)"}
formulas:
  either: "F[0, 0.5] (px >= 0.2) or G[0, 0.5] (px <= 0.3)"
  avoid: "G (d >= 0.1)"
  wait: "(py > -0.8) U[0, 0.75] (d <= 1.2)"
spec: "either and avoid and wait"
design:
  kind: open-loop
  input_bounds: {vx: [-0.3, 0.3], vy: [-0.3, 0.3]}
exogenous:
  initial_state: {px: [-0.2, 0.6], py: [-0.3, 0.3]}
"""

# 1-D chi (px only), tracking design: past operators too.
LINE = """
name: line
dynamics: {model: double-integrator-2d}
time: {horizon: 1.2, dt: 0.2}
signals: {s: "abs(px - 0.3) + norm(vx, vy)"}
spec: "G[0.4, 1.2] (O[0, 0.4] (s <= 1.5)) and (H (px >= -1) or F (px >= 0.6))"
design:
  kind: tracking
  bounds: [-3, 3]
exogenous:
  initial_state: {px: [-0.5, 0.5]}
"""

# rho = |px - 0.2| at every chi: the minimum is exactly 0, so no verdict is ever reached
# and only the gap can tell the budgets apart.
TOUCH = """
name: touch
dynamics: {model: single-integrator}
time: {horizon: 0.5, dt: 0.25}
spec: "(px >= 0.2) or (px <= 0.2) or (py >= 5)"
design:
  kind: open-loop
  input_bounds: {vx: [-1, 1], vy: [-1, 1]}
exogenous:
  initial_state: {px: [-0.3, 0.8], py: [-0.1, 0.1]}
"""


def grid(space, per_dim: int) -> np.ndarray:
    axes = [np.linspace(lo, hi, per_dim) for lo, hi in zip(space.lower, space.upper)]
    return np.stack(np.meshgrid(*axes), -1).reshape(-1, space.size)


def random_theta(mission, rng) -> dict:
    if mission.design.kind == "open-loop":
        return {"u": jnp.asarray(rng.uniform(-0.3, 0.3, (mission.steps, 2)))}
    return {"K": jnp.asarray(rng.uniform(0, 2, (2, 4))),
            "u_ref": jnp.asarray(rng.normal(size=(mission.steps, 2))),
            "x_ref": jnp.asarray(rng.normal(scale=0.3, size=(mission.steps, 4)))}


@pytest.mark.parametrize(("text", "seeds", "per_dim"), [(PLANAR, (0, 1), 81),
                                                         (LINE, (0, 1), 4001)],
                         ids=["planar-2d", "line-1d"])
def test_lower_bound_never_exceeds_the_grid_minimum(text, seeds, per_dim):
    mission = parse_mission(text, "m.yaml")
    space = exogenous_space(mission)
    rho = jax.jit(jax.vmap(robustness_fn(mission), in_axes=(None, 0)))
    points = grid(space, per_dim)
    for seed in seeds:
        rng = np.random.default_rng(seed)
        theta = random_theta(mission, rng)
        certifier = Certifier(mission, theta, seed=seed)
        values = np.asarray(rho(theta, jnp.asarray(points)))
        result = certifier.run(max_boxes=400, time_limit=30, falsify=False)
        assert result.lower <= values.min() + 1e-9
        assert result.lower <= result.upper
        assert result.verdict != CERTIFIED or values.min() > 0
        assert result.verdict != VIOLATED or result.upper < 0
        # every sub-box on its own: its bound is below the grid minimum inside it
        corners = rng.uniform(space.lower, space.upper, (32, 2, space.size))
        boxes = list(zip(corners.min(axis=1), corners.max(axis=1)))
        lower, _, _ = certifier.evaluate(boxes)
        for (lo, hi), bound in zip(boxes, lower):
            inside = np.all((points >= lo) & (points <= hi), axis=1)
            if inside.any():
                assert bound <= values[inside].min() + 1e-9


def test_the_gap_shrinks_as_the_budget_grows():
    mission = parse_mission(TOUCH, "touch.yaml")
    certifier = Certifier(mission, {"u": jnp.zeros((2, 2))})
    gaps = []
    for budget in (1, 3, 9, 33, 129, 513):
        result = certifier.run(max_boxes=budget, time_limit=60, falsify=False)
        assert result.verdict == INCONCLUSIVE and result.stop == "max-boxes"
        assert result.boxes <= budget and result.upper >= 0 >= result.lower
        gaps.append(result.gap)
    assert np.all(np.diff(gaps) <= 1e-15), gaps
    assert gaps[-1] < 0.05 * gaps[0]
    # a tolerance stops the search as soon as the gap is that small
    result = certifier.run(max_boxes=10_000, tolerance=0.05, time_limit=60, falsify=False)
    assert result.stop == "tolerance" and result.gap <= 0.05


def test_verdicts_and_the_limiting_predicate():
    mission = parse_mission(PLANAR, "m.yaml")
    steer = {"u": jnp.asarray(np.tile([0.2, -0.3], (4, 1)))}  # towards the obstacle
    result = certify_plan(mission, steer, max_boxes=2000, time_limit=30, falsify=True)
    assert result.verdict == VIOLATED and result.counterexample is not None
    assert float(robustness_fn(mission)(steer, jnp.asarray(result.counterexample))) < 0
    still = {"u": jnp.zeros((4, 2))}
    result = certify_plan(mission, still, max_boxes=5000, time_limit=30, falsify=False)
    assert result.verdict == CERTIFIED and result.lower > 0 and result.boxes > 1
    assert result.limiting.formula in mission.formulas
    assert result.limiting.predicate and 0 <= result.limiting.time <= mission.horizon
    assert result.limiting.formulas[result.limiting.formula] == min(
        result.limiting.formulas.values())
