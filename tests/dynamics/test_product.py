"""The product model of a fleet: its step is each agent's own step, its linear() the
block-diagonal of each agent's matrices, and its traced step does not grow with the agents."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from stlcg_cli.dynamics.base import euler
from stlcg_cli.dynamics.product import make_groups, product_model
from stlcg_cli.dynamics.registry import get_model

DI = get_model("double-integrator-2d")
DUBINS = get_model("dubins")
SINGLE = get_model("single-integrator")
CW = get_model("cw-satellite")


def mixed_fleet():
    # interleaved models, two of them with parameters, one discretised by Euler
    euler_di = euler(DI)
    return [("a", DI), ("b", DUBINS), ("c", DI), ("d", SINGLE), ("e", euler_di), ("f", DUBINS),
            ("g", CW)]


def random_point(model, members, seed):
    rng = np.random.default_rng(seed)
    params = {k: jnp.asarray(v * rng.uniform(0.5, 2.0)) for k, v in model.params.items()
              if v > 0}
    params.update({k: jnp.asarray(v) for k, v in model.params.items() if k not in params})
    x = rng.normal(size=len(model.states))
    u = rng.normal(size=len(model.inputs))
    w = 0.1 * rng.normal(size=len(model.disturbances))
    return params, x, u, w


def test_the_step_is_each_agents_own_step():
    members = mixed_fleet()
    model = product_model(members)
    step = jax.jit(lambda p, x, u, w: model.discretize(p, 0.5)(x, u, w))
    own_steps = {id(m): jax.jit(lambda p, x, u, w, m=m: m.discretize(p, 0.5)(x, u, w))
                 for _, m in members}
    for seed in (0, 1):
        params, x, u, w = random_point(model, members, seed)
        got = np.asarray(step(params, jnp.asarray(x), jnp.asarray(u), jnp.asarray(w)))
        want, i, j, k = [], 0, 0, 0
        for name, agent_model in members:
            n, m, nw = (len(agent_model.states), len(agent_model.inputs),
                        len(agent_model.disturbances))
            own = {p: params[f"{name}.{p}"] for p in agent_model.params}
            want.append(np.asarray(own_steps[id(agent_model)](
                own, jnp.asarray(x[i:i + n]), jnp.asarray(u[j:j + m]),
                jnp.asarray(w[k:k + nw]))))
            i, j, k = i + n, j + m, k + nw
        np.testing.assert_allclose(got, np.concatenate(want), rtol=1e-12, atol=1e-12)


def test_names_and_parameters_are_qualified_in_agent_order():
    model = product_model([("r1", SINGLE), ("r2", DI)])
    assert model.states == ("r1.px", "r1.py", "r2.px", "r2.py", "r2.vx", "r2.vy")
    assert model.inputs == ("r1.vx", "r1.vy", "r2.ux", "r2.uy")
    assert model.disturbances == ("r1.wx", "r1.wy", "r2.wx", "r2.wy")
    assert model.params == {"r2.mass": 1.0}
    assert model.param_domains == {"r2.mass": "positive"}
    assert product_model([("a", DUBINS)]).linear is None


def test_linear_is_the_block_diagonal_of_the_agents_matrices():
    members = [("a", DI), ("b", SINGLE), ("c", DI), ("d", CW), ("e", SINGLE)]
    model = product_model(members)
    params = {k: jnp.asarray(v) for k, v in model.params.items()}
    params["c.mass"] = jnp.asarray(3.0)
    A, B, E = (np.asarray(m) for m in jax.jit(model.linear, static_argnums=1)(params, 0.5))
    blocks = []
    for name, agent_model in members:
        own = {p: params[f"{name}.{p}"] for p in agent_model.params}
        blocks.append([np.asarray(m) for m in jax.jit(agent_model.linear, static_argnums=1)(
            own, 0.5)])
    from scipy.linalg import block_diag

    for which, got in enumerate((A, B, E)):
        np.testing.assert_allclose(got, block_diag(*(b[which] for b in blocks)), rtol=1e-12,
                                   atol=1e-15)


def test_agents_of_one_model_object_share_a_group():
    groups = make_groups(mixed_fleet())
    assert [g.agents for g in groups] == [("a", "c"), ("b", "f"), ("d",), ("e",), ("g",)]
    assert groups[0].states.tolist() == [[0, 1, 2, 3], [7, 8, 9, 10]]


@pytest.mark.parametrize("model_of", [lambda: DI, lambda: DUBINS])
def test_the_traced_step_does_not_grow_with_the_number_of_agents(model_of):
    def equations(count: int) -> int:
        model = product_model([(f"r{i}", model_of()) for i in range(count)])
        params = {k: jnp.asarray(v) for k, v in model.params.items()}

        def step(x, u, w):
            return model.discretize(params, 0.1)(x, u, w)

        args = (jnp.zeros(len(model.states)), jnp.zeros(len(model.inputs)),
                jnp.zeros(len(model.disturbances)))
        return len(jax.make_jaxpr(step)(*args).jaxpr.eqns)

    small, large = equations(2), equations(16)
    # parameters are stacked with one op per parameter and agent, nothing else grows
    assert large - small <= 14 * len(model_of().params)


def test_the_step_differentiates_and_vmaps():
    model = product_model([("a", DI), ("b", DUBINS)])
    params = {k: jnp.asarray(v) for k, v in model.params.items()}
    step = jax.jit(model.discretize(params, 0.1))
    x = jnp.ones(len(model.states))
    u = jnp.ones(len(model.inputs))
    w = jnp.zeros(len(model.disturbances))
    jac = jax.jacfwd(step, argnums=1)(x, u, w)
    assert jac.shape == (len(model.states), len(model.inputs))
    # inputs of one agent move only that agent's states
    assert not np.asarray(jac[:4, 2:]).any() and not np.asarray(jac[4:, :2]).any()
    batch = jax.vmap(step)(jnp.stack([x, 2 * x]), jnp.stack([u, u]), jnp.stack([w, w]))
    assert batch.shape == (2, len(model.states))
