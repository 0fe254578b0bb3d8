"""Where along the trace a formula comes closest to failing, for given exogenous parameters."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import jax
import jax.numpy as jnp
import numpy as np

from ..mission.model import Mission
from ..mission.simulate import formula_fn, rollout_fn
from ..mission.spaces import Theta


def lowest_times(
    mission: Mission, theta: Theta, queries: Sequence[tuple[str | None, np.ndarray]]
) -> list[tuple[float, int]]:
    """(time in s, step) of the lowest exact robustness of each (formula name or None for the
    spec, chi) query along its trace; one compiled program per distinct formula."""
    if not queries:
        return []
    rollout = rollout_fn(mission)
    programs: dict[str | None, Callable[[Theta, jax.Array], jax.Array]] = {}
    out = []
    for name, chi in queries:
        if name not in programs:
            formula = None if name is None else mission.formulas[name]
            trace = formula_fn(mission, formula, at="all")
            programs[name] = jax.jit(lambda t, c, f=trace: f(rollout(t, c).table))
        dtype = next(iter(theta.values())).dtype
        values = np.asarray(programs[name](theta, jnp.asarray(chi, dtype)))
        step = int(np.argmin(values))
        out.append((step * mission.dt, step))
    return out
