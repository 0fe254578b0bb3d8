"""Linear models discretised exactly by zero-order hold, and the built-in linear models."""

from __future__ import annotations

from collections.abc import Mapping

import jax
import jax.numpy as jnp
from jax.scipy.linalg import expm

from .base import Model, Step


def zero_order_hold(A: jax.Array, B: jax.Array, dt: float) -> tuple[jax.Array, jax.Array]:
    """Exact discretisation of x' = A x + B u, u held over the step: expm([[A, B], [0, 0]] dt)."""
    n, m = B.shape
    top = jnp.concatenate([A, B], axis=1)
    block = jnp.concatenate([top, jnp.zeros((m, n + m), A.dtype)], axis=0)
    M = expm(block * dt)
    return M[:n, :n], M[:n, n:]


def _linear_step(Ad: jax.Array, Bd: jax.Array, Ed: jax.Array) -> Step:
    def step(x: jax.Array, u: jax.Array, w: jax.Array) -> jax.Array:
        return Ad @ x + Bd @ u + Ed @ w

    return step


# ----------------------------------------------------------------- Clohessy-Wiltshire-Hill


def cw_mean_motion(params: Mapping[str, jax.Array]) -> jax.Array:
    """n = sqrt(mu / a^3), unless a positive ``mean_motion`` is given explicitly."""
    derived = jnp.sqrt(params["mu"] / params["semi_major_axis"] ** 3)
    given = params["mean_motion"]
    return jnp.where(given > 0, given, derived)


def cw_continuous(params: Mapping[str, jax.Array]) -> tuple[jax.Array, jax.Array]:
    """Continuous-time (A, B) of the CW-Hill equations; inputs are thrust in N."""
    n = cw_mean_motion(params)
    mass = params["mass"]
    z = jnp.zeros_like(n)
    one = jnp.ones_like(n)
    A = jnp.array(
        [
            [z, z, z, one, z, z],
            [z, z, z, z, one, z],
            [z, z, z, z, z, one],
            [3 * n**2, z, z, z, 2 * n, z],
            [z, z, z, -2 * n, z, z],
            [z, z, -(n**2), z, z, z],
        ]
    )
    B = jnp.concatenate([jnp.zeros((3, 3), A.dtype), jnp.eye(3, dtype=A.dtype) / mass])
    return A, B


def _cw_continuous(params: Mapping[str, jax.Array]) -> tuple[jax.Array, ...]:
    A, B = cw_continuous(params)
    return A, B, B


def _cw_linear(params: Mapping[str, jax.Array], dt: float) -> tuple[jax.Array, ...]:
    A, B = cw_continuous(params)
    Ad, Bd = zero_order_hold(A, B, dt)
    return Ad, Bd, Bd


def _cw_discretize(params: Mapping[str, jax.Array], dt: float) -> Step:
    return _linear_step(*_cw_linear(params, dt))


CW_SATELLITE = Model(
    id="cw-satellite",
    summary="Clohessy-Wiltshire-Hill relative motion about a circular orbit, thrust in N, "
    "exact zero-order hold",
    states=("px", "py", "pz", "vx", "vy", "vz"),
    inputs=("ux", "uy", "uz"),
    disturbances=("wx", "wy", "wz"),
    params={"mu": 3.986e14, "semi_major_axis": 6.731e6, "mean_motion": 0.0, "mass": 500.0},
    discretize=_cw_discretize,
    linear=_cw_linear,
    continuous=_cw_continuous,
    param_docs={
        "mu": "gravitational parameter (m^3/s^2)",
        "semi_major_axis": "target orbit radius a (m); n = sqrt(mu / a^3)",
        "mean_motion": "target mean motion n (rad/s); overrides a when > 0",
        "mass": "chaser mass (kg)",
    },
    disturbance_doc="force (N) added to the thrust",
    param_domains={"mu": "positive", "semi_major_axis": "positive",
                   "mean_motion": "nonnegative", "mass": "positive"},
)


# ----------------------------------------------------------------------------- integrators


def _double_integrator(dims: int) -> Model:
    axes = "xyz"[:dims]

    def linear(params: Mapping[str, jax.Array], dt: float) -> tuple[jax.Array, ...]:
        mass = params["mass"]
        eye = jnp.eye(dims, dtype=jnp.result_type(mass, float))
        Ad = jnp.block([[eye, dt * eye], [jnp.zeros_like(eye), eye]])
        Bd = jnp.concatenate([0.5 * dt**2 * eye, dt * eye]) / mass
        return Ad, Bd, Bd

    def discretize(params: Mapping[str, jax.Array], dt: float) -> Step:
        return _linear_step(*linear(params, dt))

    def continuous(params: Mapping[str, jax.Array]) -> tuple[jax.Array, ...]:
        mass = params["mass"]
        eye = jnp.eye(dims, dtype=jnp.result_type(mass, float))
        zero = jnp.zeros_like(eye)
        A = jnp.block([[zero, eye], [zero, zero]])
        B = jnp.concatenate([zero, eye]) / mass
        return A, B, B

    return Model(
        id=f"double-integrator-{dims}d",
        summary=f"point mass in {dims}-D: position and velocity, force input in N, exact "
        "zero-order hold",
        states=tuple(f"p{a}" for a in axes) + tuple(f"v{a}" for a in axes),
        inputs=tuple(f"u{a}" for a in axes),
        disturbances=tuple(f"w{a}" for a in axes),
        params={"mass": 1.0},
        discretize=discretize,
        linear=linear,
        continuous=continuous,
        param_docs={"mass": "mass (kg)"},
        disturbance_doc="force (N) added to the input, e.g. wind",
        param_domains={"mass": "positive"},
    )


DOUBLE_INTEGRATOR_2D = _double_integrator(2)
DOUBLE_INTEGRATOR_3D = _double_integrator(3)


def _single_linear(params: Mapping[str, jax.Array], dt: float) -> tuple[jax.Array, ...]:
    del params
    eye = jnp.eye(2)
    return eye, dt * eye, dt * eye


SINGLE_INTEGRATOR = Model(
    id="single-integrator",
    summary="kinematic point in 2-D: velocity input in m/s",
    states=("px", "py"),
    inputs=("vx", "vy"),
    disturbances=("wx", "wy"),
    params={},
    discretize=lambda params, dt: _linear_step(*_single_linear(params, dt)),
    linear=_single_linear,
    continuous=lambda params: (jnp.zeros((2, 2)), jnp.eye(2), jnp.eye(2)),
    disturbance_doc="velocity (m/s) added to the input, e.g. a current",
)
