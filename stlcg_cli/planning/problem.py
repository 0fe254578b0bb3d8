"""A mission turned into the functions the planner and the falsifier need."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from ..mission.model import Mission
from ..mission.simulate import effort, formula_fn, rollout_fn, smooth_formula_fn
from ..mission.spaces import (
    DesignSpace,
    ExogenousSpace,
    Theta,
    design_space,
    exogenous_space,
)

ThetaChiFn = Callable[[Theta, jax.Array], jax.Array]


@dataclass(frozen=True)
class Problem:
    """theta and chi spaces plus exact and smooth robustness and the cost J(theta, chi).

    J = -rho_k(theta, chi) + lambda * dt * sum ||u||_1 (the paper's cost, to minimise).
    """

    mission: Mission
    design: DesignSpace
    chi: ExogenousSpace
    smoothing: float
    rho_exact: ThetaChiFn
    rho_smooth: ThetaChiFn
    effort: ThetaChiFn
    cost: ThetaChiFn
    formulas_exact: ThetaChiFn  # (n_formulas,) exact robustness of each named formula
    #: J(theta, chi) with the smooth robustness at a runtime k: (theta, chi, k) -> J; one
    #: compiled program serves every k (the global search's smoothing continuation).
    cost_at: Callable[[Theta, jax.Array, jax.Array], jax.Array] | None = None

    @property
    def chi_lower(self) -> jax.Array:
        return jnp.asarray(self.chi.lower)

    @property
    def chi_upper(self) -> jax.Array:
        return jnp.asarray(self.chi.upper)

    def theta_bounds(self) -> tuple[Theta, Theta]:
        return (
            {k: jnp.asarray(v) for k, v in self.design.lower.items()},
            {k: jnp.asarray(v) for k, v in self.design.upper.items()},
        )


def make_problem(mission: Mission, smoothing: float) -> Problem:
    """Compile the mission's rollout, robustness and cost once."""
    rollout = rollout_fn(mission)
    exact = formula_fn(mission)
    smooth = formula_fn(mission, smoothing=smoothing)
    named = [formula_fn(mission, f) for f in mission.formulas.values()]
    weight = float(mission.cost.effort_weight)

    def rho_exact(theta: Theta, chi: jax.Array) -> jax.Array:
        return exact(rollout(theta, chi).table)

    def rho_smooth(theta: Theta, chi: jax.Array) -> jax.Array:
        return smooth(rollout(theta, chi).table)

    def effort_of(theta: Theta, chi: jax.Array) -> jax.Array:
        return effort(mission, rollout(theta, chi))

    def cost(theta: Theta, chi: jax.Array) -> jax.Array:
        r = rollout(theta, chi)
        return -smooth(r.table) + weight * effort(mission, r)

    smooth_at = smooth_formula_fn(mission)

    def cost_at(theta: Theta, chi: jax.Array, k: jax.Array) -> jax.Array:
        r = rollout(theta, chi)
        return -smooth_at(r.table, k) + weight * effort(mission, r)

    def formulas_exact(theta: Theta, chi: jax.Array) -> jax.Array:
        table = rollout(theta, chi).table
        if not named:
            return jnp.zeros((0,), table.dtype)
        return jnp.stack([f(table) for f in named])

    return Problem(
        mission=mission,
        design=design_space(mission),
        chi=exogenous_space(mission),
        smoothing=float(smoothing),
        rho_exact=rho_exact,
        rho_smooth=rho_smooth,
        effort=effort_of,
        cost=cost,
        formulas_exact=formulas_exact,
        cost_at=cost_at,
    )


def sample_uniform(space: ExogenousSpace, rng: np.random.Generator, n: int) -> np.ndarray:
    """n chi drawn uniformly in the box."""
    return rng.uniform(space.lower, space.upper, size=(n, space.size))


def latin_hypercube(space: ExogenousSpace, rng: np.random.Generator, n: int) -> np.ndarray:
    """n space-filling chi: one sample in each of n strata along every dimension."""
    if n <= 0:
        return np.zeros((0, space.size))
    strata = np.stack([rng.permutation(n) for _ in range(space.size)], axis=1)
    u = (strata + rng.uniform(size=(n, space.size))) / n
    return space.lower + u * (space.upper - space.lower)


def corners(space: ExogenousSpace, rng: np.random.Generator, limit: int) -> np.ndarray:
    """All 2^d corners of the chi box when there are at most ``limit``, else ``limit`` random
    corners (always including the all-low and all-high ones)."""
    d = space.size
    widths = space.upper - space.lower
    free = np.flatnonzero(widths > 0)
    if limit <= 0 or free.size == 0:
        return np.zeros((0, d))
    if 2 ** free.size <= limit:
        bits = (np.arange(2 ** free.size)[:, None] >> np.arange(free.size)[None, :]) & 1
    else:
        bits = rng.integers(0, 2, size=(limit, free.size))
        bits[0], bits[-1] = 0, 1
    out = np.broadcast_to(space.lower, (bits.shape[0], d)).copy()
    out[:, free] = np.where(bits == 1, space.upper[free], space.lower[free])
    return out
