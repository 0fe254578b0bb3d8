"""The contract every dynamics model meets: names, parameters and a discrete-time step."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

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
