"""Checks of a mission's hard constraints that need no plan: infeasible at t = 0."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from ..errors import SpecError
from ..mission.model import Mission
from ..mission.simulate import actuator_bounds
from ..mission.spaces import design_space


def _start_bounds(mission: Mission) -> dict[str, tuple[jnp.ndarray, jnp.ndarray]]:
    """Intervals holding every admissible value of the states, inputs and t at t = 0, over the
    exogenous box and the whole design box."""
    from ..problem import inclusion as iv

    model = mission.model
    ex = mission.exogenous.initial_state
    x_lo = np.array([ex[s].lo if s in ex else mission.initial_state[s] for s in model.states])
    x_hi = np.array([ex[s].hi if s in ex else mission.initial_state[s] for s in model.states])
    design = design_space(mission)
    if mission.design.kind == "open-loop":
        u_lo, u_hi = design.lower["u"][0], design.upper["u"][0]
    else:
        k_lo, k_hi = design.lower["K"], design.upper["K"]
        r_lo, r_hi = design.lower["u_ref"][0], design.upper["u_ref"][0]
        xr_lo, xr_hi = design.lower["x_ref"][0], design.upper["x_ref"][0]
        dx = iv.sub((jnp.asarray(x_lo), jnp.asarray(x_hi)),
                    (jnp.asarray(xr_lo), jnp.asarray(xr_hi)))
        prod = iv.mul((jnp.asarray(k_lo), jnp.asarray(k_hi)), (dx[0][None, :], dx[1][None, :]))
        fb = (jnp.sum(prod[0], axis=1), jnp.sum(prod[1], axis=1))
        u_lo, u_hi = iv.sub((jnp.asarray(r_lo), jnp.asarray(r_hi)), fb)
        limits = actuator_bounds(mission)
        if limits is not None:
            u_lo = np.clip(np.asarray(u_lo), *limits)
            u_hi = np.clip(np.asarray(u_hi), *limits)
    leaves: dict[str, tuple[jnp.ndarray, jnp.ndarray]] = {}
    for i, s in enumerate(model.states):
        leaves[s] = (jnp.asarray([x_lo[i]], float), jnp.asarray([x_hi[i]], float))
    for j, u in enumerate(model.inputs):
        leaves[u] = (jnp.asarray([u_lo[j]], float), jnp.asarray([u_hi[j]], float))
    leaves["t"] = (jnp.zeros(1), jnp.zeros(1))
    return leaves


def check_initial_feasibility(mission: Mission) -> None:
    """SpecError (located at the constraint) for a hard constraint whose window holds t = 0
    and that every admissible start violates (an interval bound at t = 0 proves it)."""
    starting = [c for c in mission.constraints.values() if c.first == 0]
    if not starting:
        return
    from ..problem import ExpressionBounder

    bounder = ExpressionBounder(_start_bounds(mission), mission.signals, 1)
    for c in starting:
        lo, hi = (float(v[0]) for v in bounder.pair(c.expr))
        if not (np.isfinite(lo) or np.isfinite(hi)):
            continue
        problems = []
        if c.lo is not None and hi < c.lo:
            problems.append(f"{c.text} <= {hi:.6g} < {c.lo:g} (its lower bound)")
        if c.hi is not None and lo > c.hi:
            problems.append(f"{c.text} >= {lo:.6g} > {c.hi:g} (its upper bound)")
        if problems:
            raise SpecError(
                f"constraint '{c.name}' is violated at t = 0 by every admissible start: "
                + "; ".join(problems)
                + " over the initial state box and the design box; no plan can satisfy it",
                text=mission.text or None, line=c.line, column=c.column, source=mission.source,
            )
