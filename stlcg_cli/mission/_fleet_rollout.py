"""The affine closed loop of a fleet of linear agents, agent by agent.

A fleet's product model is block-diagonal, and so is its closed loop: an open-loop design
drives each agent alone, and a tracking fleet's gain is block-diagonal (``Design.entry_bounds``
pins every other entry of K to 0). Simulating the whole fleet with its dense block-diagonal
matrices costs O(N^2) per step for N agents; this module simulates each group of agents of
one model as one ``vmap`` of ``simulate.affine_states`` over its agents instead: O(N) work, and
a program whose size does not depend on N.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import jax
import jax.numpy as jnp
import numpy as np

from ..dynamics.product import Group, make_groups
from .model import Mission

#: (A, B, E) of each group's agents, stacked: (agents, n, n), (agents, n, m), (agents, n, w).
GroupMatrices = tuple[tuple[jax.Array, jax.Array, jax.Array], ...]
AffineStates = Callable[[jax.Array, jax.Array, jax.Array], jax.Array]


def fleet_groups(mission: Mission) -> tuple[Group, ...]:
    """The mission's agents grouped by model, with their indices in the product's vectors."""
    return make_groups([(a.name, a.model) for a in mission.agents.values()])


def group_matrices(groups: Sequence[Group], params: dict[str, jax.Array], dt: float,
                   dtype: jnp.dtype) -> GroupMatrices:
    out = []
    for g in groups:
        A, B, E = g.stacked_linear(params, dt)
        out.append((A.astype(dtype), B.astype(dtype), E.astype(dtype)))
    return tuple(out)


def fleet_states(
    groups: Sequence[Group],
    matrices: GroupMatrices,
    x0: jax.Array,
    inputs: jax.Array,
    w: jax.Array,
    affine_states: AffineStates,
    *,
    K: jax.Array | None = None,
    x_ref: jax.Array | None = None,
) -> jax.Array:
    """x_0 .. x_T of the fleet, (T + 1, n): each agent's x_{k+1} = Phi x_k + d_k with
    Phi = A (open loop, ``inputs`` the plan u_k) or A - B K_i (tracking: ``inputs`` u_ref,
    K_i agent i's own block of K, d_k = B (u_ref + K_i x_ref) + E w_k)."""
    steps = w.shape[0]
    parts = []
    for g, (A, B, E) in zip(groups, matrices):
        u = jnp.moveaxis(inputs[:steps][:, g.inputs], 1, 0)  # (agents, T, m)
        drive = jnp.einsum("anm,atm->atn", B, u)
        Phi = A
        if K is not None and x_ref is not None:
            K_g = K[g.inputs[:, :, None], g.states[:, None, :]]  # (agents, m, n)
            Phi = A - jnp.einsum("anm,amk->ank", B, K_g)
            refs = jnp.moveaxis(x_ref[:steps][:, g.states], 1, 0)  # (agents, T, n)
            drive = drive + jnp.einsum("anm,amk,atk->atn", B, K_g, refs)
        if g.disturbances.shape[1]:
            drive = drive + jnp.einsum("anw,atw->atn", E, jnp.moveaxis(
                w[:, g.disturbances], 1, 0))
        xs = jax.vmap(affine_states)(Phi, x0[g.states], drive)  # (agents, T + 1, n)
        parts.append(jnp.moveaxis(xs, 0, 1).reshape(steps + 1, -1))
    order = np.concatenate([g.states.reshape(-1) for g in groups])
    back = np.empty_like(order)
    back[order] = np.arange(order.size)
    return jnp.concatenate(parts, axis=1)[:, back]
