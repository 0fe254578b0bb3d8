"""The projected-Adam optimiser: its step scale and best-iterate bookkeeping."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from stlcg_cli.problem import projected_adam


def _quadratic(theta, target):
    return jnp.sum((theta["x"] - target) ** 2)


def _run(scale: float, start: float = 0.0):
    lower, upper = {"x": jnp.full(3, -5.0)}, {"x": jnp.full(3, 5.0)}
    run = jax.jit(lambda th, t, s: projected_adam(_quadratic, lower, upper, iterations=50,
                                                  learning_rate=0.1)(th, t, scale=s))
    return run({"x": jnp.full(3, start)}, jnp.asarray([1.0, -1.0, 2.0]), jnp.asarray(scale))


def test_the_step_scale_multiplies_every_update():
    # Adam's first update is about the learning rate per coordinate whatever the gradient,
    # so after one step the distance moved is proportional to the scale
    lower, upper = {"x": jnp.full(3, -5.0)}, {"x": jnp.full(3, 5.0)}
    target = jnp.asarray([1.0, -1.0, 2.0])
    gains = []
    for scale in (1.0, 0.2):
        one = projected_adam(_quadratic, lower, upper, iterations=1, learning_rate=0.1)
        result = one({"x": jnp.zeros(3)}, target, scale=jnp.asarray(scale))
        # one iteration: losses[0] is the start's loss, result.loss the one step's
        gains.append(float(result.losses[0]) - float(result.loss))
    assert gains[0] > gains[1] > 0


def test_scale_zero_never_moves_and_returns_the_start():
    result = _run(0.0, start=0.5)
    np.testing.assert_array_equal(result.theta["x"], jnp.full(3, 0.5))
    assert float(result.loss) == float(result.losses[0])


def test_a_full_step_converges_and_losses_start_at_the_start():
    result = _run(1.0)
    assert float(result.losses[0]) == 6.0  # 1 + 1 + 4 at the start
    assert float(result.loss) < 0.2
