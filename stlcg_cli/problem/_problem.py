"""A mission turned into the functions the planner and the falsifier need."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from ..jaxsetup import put
from ..mission.constraints import constraint_traces_fn, margins, quadratic_terms
from ..mission.model import Mission
from ..mission.simulate import (
    Rollout,
    effort,
    formula_fn,
    rollout_fn,
    smooth_formula_fn,
    table_names,
)
from ..mission.spaces import (
    DesignSpace,
    ExogenousSpace,
    Theta,
    design_space,
    exogenous_space,
)

ThetaChiFn = Callable[[Theta, jax.Array], jax.Array]

#: Default weight mu of the exact penalty on hard-constraint violation (see ``Problem``).
CONSTRAINT_WEIGHT = 100.0


@dataclass(frozen=True)
class Problem:
    """theta and chi spaces plus exact and smooth robustness and the cost J(theta, chi).

    J = -rho_k(theta, chi) + lambda * dt * sum ||u||_1 (the paper's cost, to minimise) plus the
    mission's quadratic cost terms. Hard constraints are kept apart: ``violation`` is
    sum_c max(0, -m_c) of the smooth constraint margins m_c (each at most the exact margin,
    so a zero violation means every constraint holds exactly); the planner adds
    ``constraint_weight`` times it, summed over the examples, to its loss (an exact penalty).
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
    quadratic: ThetaChiFn  # (3,) the quadratic cost terms: state, input, terminal
    constraint_names: tuple[str, ...]
    constraints_exact: ThetaChiFn  # (n_c,) exact margin of each constraint
    constraints_smooth: ThetaChiFn  # (n_c,) smooth (soft-min) margins
    constraint_traces: ThetaChiFn  # (n_c, N) per-step margins (+inf off window)
    values_exact: ThetaChiFn  # (1 + n_c,): rho, then the constraint margins
    values_smooth: ThetaChiFn  # the same, smooth
    violation: ThetaChiFn  # sum_c max(0, -smooth margin_c)
    cost_and_violation: Callable[[Theta, jax.Array], tuple[jax.Array, jax.Array]]
    #: (J, violation) with the spec's smooth robustness at a runtime k: (theta, chi, k); one
    #: compiled program serves every k (the global search's smoothing continuation). The
    #: constraint violation is always at the planner's k.
    cost_and_violation_at: Callable[[Theta, jax.Array, jax.Array], tuple[jax.Array, jax.Array]]
    constraint_weight: float = CONSTRAINT_WEIGHT

    @property
    def has_constraints(self) -> bool:
        return bool(self.constraint_names)

    def theta_bounds(self) -> tuple[Theta, Theta]:
        return (
            {k: put(v) for k, v in self.design.lower.items()},
            {k: put(v) for k, v in self.design.upper.items()},
        )


def make_problem(
    mission: Mission, smoothing: float, *, constraint_weight: float = CONSTRAINT_WEIGHT
) -> Problem:
    """Compile the mission's rollout, robustness, constraints and cost once."""
    from ..limits import check_smoothing

    check_smoothing(float(smoothing), "smoothing")
    rollout = rollout_fn(mission)
    exact = formula_fn(mission)
    smooth = formula_fn(mission, smoothing=smoothing)
    named = [formula_fn(mission, f) for f in mission.formulas.values()]
    weight = float(mission.cost.effort_weight)
    quadratic_on = mission.cost.quadratic
    traces_of = constraint_traces_fn(mission, table_names(mission))
    k = float(smoothing)

    def rho_exact(theta: Theta, chi: jax.Array) -> jax.Array:
        return exact(rollout(theta, chi).table)

    def rho_smooth(theta: Theta, chi: jax.Array) -> jax.Array:
        return smooth(rollout(theta, chi).table)

    def effort_of(theta: Theta, chi: jax.Array) -> jax.Array:
        return effort(mission, rollout(theta, chi))

    def quadratic(theta: Theta, chi: jax.Array) -> jax.Array:
        r = rollout(theta, chi)
        return quadratic_terms(mission, r.states, r.inputs)

    def cost_of(r: Rollout) -> jax.Array:
        J = -smooth(r.table) + weight * effort(mission, r)
        if quadratic_on:
            J = J + jnp.sum(quadratic_terms(mission, r.states, r.inputs))
        return J

    def cost(theta: Theta, chi: jax.Array) -> jax.Array:
        return cost_of(rollout(theta, chi))

    def cost_and_violation(theta: Theta, chi: jax.Array) -> tuple[jax.Array, jax.Array]:
        r = rollout(theta, chi)
        return cost_of(r), jnp.sum(jax.nn.relu(-margins(traces_of(r.table), k)))

    def constraint_traces(theta: Theta, chi: jax.Array) -> jax.Array:
        return traces_of(rollout(theta, chi).table)

    def constraints_exact(theta: Theta, chi: jax.Array) -> jax.Array:
        return margins(constraint_traces(theta, chi))

    def constraints_smooth(theta: Theta, chi: jax.Array) -> jax.Array:
        return margins(constraint_traces(theta, chi), k)

    def values_exact(theta: Theta, chi: jax.Array) -> jax.Array:
        table = rollout(theta, chi).table
        return jnp.concatenate([exact(table)[None], margins(traces_of(table))])

    def values_smooth(theta: Theta, chi: jax.Array) -> jax.Array:
        table = rollout(theta, chi).table
        return jnp.concatenate([smooth(table)[None], margins(traces_of(table), k)])

    def violation(theta: Theta, chi: jax.Array) -> jax.Array:
        return jnp.sum(jax.nn.relu(-constraints_smooth(theta, chi)))

    smooth_at = smooth_formula_fn(mission)

    def cost_and_violation_at(
        theta: Theta, chi: jax.Array, k_run: jax.Array
    ) -> tuple[jax.Array, jax.Array]:
        r = rollout(theta, chi)
        J = -smooth_at(r.table, k_run) + weight * effort(mission, r)
        if quadratic_on:
            J = J + jnp.sum(quadratic_terms(mission, r.states, r.inputs))
        return J, jnp.sum(jax.nn.relu(-margins(traces_of(r.table), k)))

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
        quadratic=quadratic,
        constraint_names=tuple(mission.constraints),
        constraints_exact=constraints_exact,
        constraints_smooth=constraints_smooth,
        constraint_traces=constraint_traces,
        values_exact=values_exact,
        values_smooth=values_smooth,
        violation=violation,
        cost_and_violation=cost_and_violation,
        constraint_weight=float(constraint_weight),
        cost_and_violation_at=cost_and_violation_at,
    )


def sample_uniform(space: ExogenousSpace, rng: np.random.Generator, n: int) -> np.ndarray:
    """n chi drawn uniformly in the box."""
    return rng.uniform(space.lower, space.upper, size=(n, space.size))


def latin_hypercube(space: ExogenousSpace, rng: np.random.Generator, n: int) -> np.ndarray:
    """n space-filling chi: one sample in each of n strata along every dimension."""
    if n <= 0 or space.size == 0:
        return np.zeros((max(n, 0), space.size))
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
