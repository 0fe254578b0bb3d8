"""The contract every dynamics model meets: names, parameters and a discrete-time step."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace

import jax

#: x_{k+1} = step(x_k, u_k, w_k) for one (params, dt), built once by ``Model.discretize``.
Step = Callable[[jax.Array, jax.Array, jax.Array], jax.Array]


@dataclass(frozen=True)
class Model:
    """A differentiable discrete-time dynamics model.

    ``discretize(params, dt)`` builds the step for given parameter values (a mapping of JAX
    scalars, so parameters can be differentiated and vmapped) and sample time; expensive work
    such as a matrix exponential happens there, once per simulation, not once per step.
    ``linear(params, dt)``, when present, returns (A, B, E) with
    x_{k+1} = A x_k + B u_k + E w_k exactly (used by the mixed-integer baseline).
    """

    id: str
    summary: str
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    disturbances: tuple[str, ...]
    params: Mapping[str, float]
    discretize: Callable[[Mapping[str, jax.Array], float], Step]
    linear: Callable[[Mapping[str, jax.Array], float], tuple[jax.Array, ...]] | None = None
    #: ``continuous(params)`` -> (A, B, E) of x' = A x + B u + E w, when the model is linear
    #: time-invariant: what ``euler`` discretises.
    continuous: Callable[[Mapping[str, jax.Array]], tuple[jax.Array, ...]] | None = None
    param_docs: Mapping[str, str] = field(default_factory=dict)
    disturbance_doc: str = ""
    #: Where a parameter's value makes physical sense: "positive" (> 0), "nonnegative" (>= 0);
    #: unlisted parameters take any finite value. Mission files are checked against it.
    param_domains: Mapping[str, str] = field(default_factory=dict)

    def param_problem(self, name: str, value: float) -> str | None:
        """Why ``value`` is outside parameter ``name``'s domain, or None if it is inside."""
        domain = self.param_domains.get(name)
        if domain == "positive" and not value > 0:
            return f"parameter '{name}' of model '{self.id}' must be positive"
        if domain == "nonnegative" and not value >= 0:
            return f"parameter '{name}' of model '{self.id}' must be >= 0"
        return None

    def step(
        self, x: jax.Array, u: jax.Array, w: jax.Array, params: Mapping[str, jax.Array], dt: float
    ) -> jax.Array:
        """One step x_{k+1} = f(x_k, u_k, w_k, params, dt)."""
        return self.discretize(params, dt)(x, u, w)


#: The discretisations a mission may ask for (``dynamics.discretization``).
DISCRETIZATIONS = ("exact", "euler")


def euler(model: Model) -> Model:
    """The model discretised by forward Euler, x_{k+1} = x_k + dt (A x_k + B u_k + E w_k), as
    stlpy's linear systems are written; needs ``model.continuous``. The exact discretisation
    (the model's own) is what the built-in linear models use by default."""
    continuous = model.continuous
    if continuous is None:
        from ..errors import SpecError

        raise SpecError(f"model '{model.id}' has no continuous-time form, so it has only its "
                        "own (exact) discretisation")

    def linear(params: Mapping[str, jax.Array], dt: float) -> tuple[jax.Array, ...]:
        import jax.numpy as jnp

        A, B, E = continuous(params)
        return jnp.eye(A.shape[0], dtype=A.dtype) + dt * A, dt * B, dt * E

    def discretize(params: Mapping[str, jax.Array], dt: float) -> Step:
        Ad, Bd, Ed = linear(params, dt)

        def step(x: jax.Array, u: jax.Array, w: jax.Array) -> jax.Array:
            return Ad @ x + Bd @ u + Ed @ w

        return step

    return replace(model, summary=f"{model.summary} (forward Euler)", discretize=discretize,
                   linear=linear)
