"""Fleet missions: the agents: block read into one ordinary mission in qualified names, its
rollout equal to each agent's own, and located errors for what an agent gets wrong."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest

from stlcg_cli.errors import SpecError
from stlcg_cli.mission.loader import parse_mission
from stlcg_cli.mission.simulate import rollout_fn
from stlcg_cli.mission.spaces import exogenous_space
from tests.fleet_missions import fleet_text, one_agent_text


def test_a_fleet_is_one_mission_in_qualified_names():
    m = parse_mission(fleet_text())
    assert m.model.id == "fleet" and list(m.agents) == ["a1", "a2"]
    assert m.model.states == ("a1.px", "a1.py", "a2.px", "a2.py")
    assert m.model.inputs == ("a1.vx", "a1.vy", "a2.vx", "a2.vy")
    assert list(m.exogenous.initial_state) == ["a1.px", "a1.py", "a2.px", "a2.py"]
    assert m.exogenous.initial_state["a2.px"].lo == pytest.approx(2.95)
    assert set(m.constraints) == {"a1.arena", "a2.arena"}
    assert dict(m.cost.input_weights) == {"a1.vx": 0.01, "a2.vx": 0.01}
    assert m.design.init["u"].shape == (2, 4)  # 4 steps, a knot every 2 (hold): 2 knots


def test_a_mission_without_agents_is_one_agent_unchanged():
    m = parse_mission(one_agent_text("single-integrator", 0.0))
    assert not m.agents and m.model.id == "single-integrator"
    assert m.model.states == ("px", "py")


@pytest.mark.parametrize("models", [("single-integrator", "double-integrator-2d"),
                                    ("double-integrator-2d", "double-integrator-2d",
                                     "single-integrator")])
def test_the_fleet_rollout_is_each_agents_own_rollout(models):
    fleet = parse_mission(fleet_text(models))
    rng = np.random.default_rng(len(models))
    u = rng.uniform(-1, 1, size=fleet.design.init["u"].shape)
    chi_space = exogenous_space(fleet)
    chi = rng.uniform(chi_space.lower, chi_space.upper)
    got = rollout_fn(fleet)({"u": jnp.asarray(u)}, jnp.asarray(chi))
    for i, model in enumerate(models, 1):
        own = parse_mission(one_agent_text(model, 3.0 * (i - 1)))

        states = [fleet.model.states.index(f"a{i}.{s}") for s in own.model.states]
        inputs = [fleet.model.inputs.index(f"a{i}.{q}") for q in own.model.inputs]
        own_chi = [chi[chi_space.names.index(f"a{i}.{q}")] for q in exogenous_space(own).names]
        want = rollout_fn(own)({"u": jnp.asarray(u[:, inputs])}, jnp.asarray(own_chi))
        np.testing.assert_allclose(np.asarray(got.states)[:, states], want.states, atol=1e-12)
        np.testing.assert_allclose(np.asarray(got.inputs)[:, inputs], want.inputs, atol=1e-12)


@pytest.mark.parametrize(("old", "new", "message"), [
    ("model: double-integrator-2d}", "model: double-integratr-2d}",
     "did you mean 'double-integrator-2d'"),
    ("  a2:\n    dynamics", "  a2:\n    desgn: {}\n    dynamics", "did you mean 'design'"),
    ("time:", "dynamics: {model: single-integrator}\ntime:",
     "each agent has its own dynamics"),
    ("dist(a, b)", "dist(a, goal)", "unknown agent 'goal'"),
    ("  fleet: [a1, a2]", "  fleet: [a1, a3]", "a3"),
    ("cost: {input_weights: {ux: 0.01}}", "cost: {input_weights: {ux: 0.01}, effort_weight: 2}",
     "one weight for the whole fleet"),
])
def test_located_errors(old, new, message):
    text = fleet_text(("single-integrator", "double-integrator-2d"),
                      extra="cost: {effort_weight: 1}\n" if "effort" in new else "")
    assert old in text
    with pytest.raises(SpecError, match=message) as info:
        parse_mission(text.replace(old, new, 1), source="fleet.yaml")
    assert "fleet.yaml:" in str(info.value) and "^" in str(info.value)
