"""The jaxpr interval interpreter and the interval rollout: sampled values stay inside."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from stlcg_cli.certify import IV, interval_eval_jaxpr, interval_rollout_fn
from stlcg_cli.errors import SpecError
from stlcg_cli.mission.loader import parse_mission
from stlcg_cli.mission.simulate import rollout_fn
from stlcg_cli.mission.spaces import exogenous_space
from stlcg_cli.stl.expressions import safe_norm
from tests.helpers import DUBINS_SHORT as DUBINS


def test_dubins_interval_rollout_contains_sampled_trajectories():
    mission = parse_mission(DUBINS, "dubins.yaml")
    space = exogenous_space(mission)
    rng = np.random.default_rng(0)
    theta = {"u": jnp.asarray(np.stack([rng.uniform(0.1, 0.5, 10),
                                        rng.uniform(-1, 1, 10)], axis=1))}
    bounds = jax.jit(interval_rollout_fn(mission))
    rollout = jax.jit(jax.vmap(lambda c: rollout_fn(mission)(theta, c).table[:, :6]))
    for lo, hi in [(space.lower, space.upper),
                   (space.lower, 0.5 * (space.lower + space.upper))]:
        b_lo, b_hi = (np.asarray(v) for v in bounds(theta, jnp.asarray(lo), jnp.asarray(hi)))
        chis = rng.uniform(lo, hi, size=(300, space.size))
        chis[:2] = lo, hi
        tables = np.asarray(rollout(jnp.asarray(chis)))
        assert np.all(tables >= b_lo - 1e-12) and np.all(tables <= b_hi + 1e-12)
        assert np.all(np.isfinite(b_lo)) and np.all(b_hi - b_lo < 1.0)  # finite, not absurd


def _check(fn, lo, hi, rng):
    closed = jax.make_jaxpr(fn)(jnp.asarray(lo))
    (out,) = jax.jit(lambda a, b: interval_eval_jaxpr(closed, IV(a, b)))(jnp.asarray(lo),
                                                                          jnp.asarray(hi))
    xs = rng.uniform(lo, hi, size=(400, len(lo)))
    values = np.asarray(jax.jit(jax.vmap(fn))(jnp.asarray(xs)))
    assert np.all(values >= np.asarray(out.lo) - 1e-12)
    assert np.all(values <= np.asarray(out.hi) + 1e-12)


def test_interpreter_rules_enclose_sampled_values():
    rng = np.random.default_rng(1)
    M = rng.normal(size=(3, 3))

    def fn(x):
        y = M @ x + jnp.array([1.0, -2.0, 0.5]) * x ** 2
        z = jnp.concatenate([jnp.sin(y[:2]) / (2.0 + jnp.cos(x[2])), jnp.sqrt(x[1:] ** 2 + 1)])
        return jnp.stack([safe_norm(z), jnp.exp(-x[0]) * jnp.maximum(x[1], x[2]),
                          jnp.sum(jnp.abs(z)), jnp.reshape(jnp.outer(x, x), (-1,))[4]])

    _check(fn, np.array([-0.5, 0.2, -1.0]), np.array([0.3, 0.9, 1.0]), rng)


def test_unknown_primitives_are_refused():
    closed = jax.make_jaxpr(jnp.tanh)(jnp.zeros(2))
    with pytest.raises(SpecError, match="cannot bound primitive 'tanh'"):
        interval_eval_jaxpr(closed, IV(jnp.zeros(2), jnp.ones(2)))
    # exact inputs are simply evaluated, whatever the primitive
    (out,) = interval_eval_jaxpr(closed, jnp.ones(2))
    np.testing.assert_allclose(np.asarray(out), np.tanh(1.0))
