"""The unicycle (Dubins car, Turtlebot 3) model, integrated with RK4 substeps."""

from __future__ import annotations

from collections.abc import Mapping

import jax
import jax.numpy as jnp

from .base import Model, Step

#: RK4 substeps per sample; with inputs held over the sample this is accurate to ~1e-8 at
#: the Turtlebot demo's 0.1 s and far better than the reference's single Euler step.
SUBSTEPS = 4


def unicycle_rhs(state: jax.Array, u: jax.Array, w: jax.Array) -> jax.Array:
    """d/dt (x, y, heading) for speed v, turn rate omega and a drift velocity (wx, wy)."""
    heading = state[2]
    v, omega = u[0], u[1]
    return jnp.stack([v * jnp.cos(heading) + w[0], v * jnp.sin(heading) + w[1], omega])


def _discretize(params: Mapping[str, jax.Array], dt: float) -> Step:
    del params
    h = dt / SUBSTEPS

    def rk4(state: jax.Array, u: jax.Array, w: jax.Array) -> jax.Array:
        k1 = unicycle_rhs(state, u, w)
        k2 = unicycle_rhs(state + 0.5 * h * k1, u, w)
        k3 = unicycle_rhs(state + 0.5 * h * k2, u, w)
        k4 = unicycle_rhs(state + h * k3, u, w)
        return state + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)

    def step(state: jax.Array, u: jax.Array, w: jax.Array) -> jax.Array:
        out = state
        for _ in range(SUBSTEPS):  # a fixed, small unroll inside one step, not over time
            out = rk4(out, u, w)
        return out

    return step


DUBINS = Model(
    id="dubins",
    summary="unicycle / Turtlebot 3: position, heading; inputs speed v (m/s) and turn rate "
    f"omega (rad/s); RK4 with {SUBSTEPS} substeps",
    states=("x", "y", "heading"),
    inputs=("v", "omega"),
    disturbances=("wx", "wy"),
    params={},
    discretize=_discretize,
    disturbance_doc="drift velocity (m/s) in the world frame, e.g. wheel slip",
)
