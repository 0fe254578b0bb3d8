"""Closed loops that are affine in chi: the base signal table is exactly Phi chi + c.

A linear model (``model.linear``) with no model parameter in chi, under either design kind
with theta fixed (u = u_ref - K (x - x_ref), or u = the plan), maps chi (initial state and
disturbance) affinely to every state and input. ``AffineFitter`` takes Phi as the Jacobian of
the rollout (exact for an affine map, up to rounding) and checks the fit numerically at box
corners and random points; the measured discrepancy, times a safety factor, plus a relative
margin becomes the forms' error bound, so rounding in the rollout cannot break soundness.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..mission.model import Mission
from ..mission.simulate import rollout_fn
from ..mission.spaces import Theta, exogenous_space
from ..problem import Affine, corners
from . import _compiling as compiling

#: Relative margin on every affine column (covers rounding in the rollout and in Phi).
AFFINE_REL = 1e-9
#: A fit worse than this (relative to the signal's scale) means the loop is not affine.
FIT_TOLERANCE = 1e-7


class AffineLoop(NamedTuple):
    """base(chi) = base0 + Phi (chi - centre) + e, |e| <= err, for chi in the box.

    base0 and err are (N, n_base); Phi is (N, n_base, d); the base columns are the states, the
    inputs and t, in ``table_names`` order. A pytree of arrays, so it passes through jit.
    """

    centre: jax.Array
    base0: jax.Array
    Phi: jax.Array
    err: jax.Array

    def forms(self, centre: jax.Array, radius: jax.Array) -> list[Affine]:
        """One Affine form per base column over the box centre +- radius (z in [-1, 1]^d)."""
        a = self.base0 + jnp.einsum("ncd,d->nc", self.Phi, centre - self.centre)
        G = self.Phi * radius[None, None, :]
        return [Affine(a[:, c], G[:, c, :], self.err[:, c]) for c in range(a.shape[1])]


def structurally_affine(mission: Mission) -> bool:
    """Whether the closed loop is affine in chi: a linear model, no model parameter in chi and
    no actuator saturation (a saturated loop is piecewise affine: the interval engine bounds
    it)."""
    return (
        mission.model.linear is not None
        and not exogenous_space(mission).param_names
        and not (mission.design.kind == "tracking" and mission.design.actuator_limits)
    )


class AffineFitter:
    """Phi and c of one mission's base table, compiled once and fitted per theta."""

    def __init__(self, mission: Mission) -> None:
        self.mission = mission
        self.space = exogenous_space(mission)
        n_base = len(mission.model.states) + len(mission.model.inputs) + 1
        rollout = rollout_fn(mission)

        def base(theta: Theta, chi: jax.Array) -> jax.Array:
            return rollout(theta, chi).table[:, :n_base]

        self._base = compiling.jit(base)
        self._jacobian = compiling.jit(jax.jacfwd(base, argnums=1))
        self._many = compiling.jit(jax.vmap(base, in_axes=(None, 0)))

    def __call__(self, theta: Theta, *, seed: int = 0) -> AffineLoop | None:
        """The affine loop of this theta over the chi box, or None if the fit fails."""
        if not structurally_affine(self.mission):
            return None
        space = self.space
        lower, upper = space.lower, space.upper
        centre = 0.5 * (lower + upper)
        radius = 0.5 * (upper - lower)
        c = jnp.asarray(centre)
        base0 = np.asarray(self._base(theta, c))
        Phi = np.asarray(self._jacobian(theta, c))
        rng = np.random.default_rng(seed)
        probes = np.concatenate([
            corners(space, rng, 64),
            rng.uniform(lower, upper, size=(32, space.size)),
        ])
        actual = np.asarray(self._many(theta, jnp.asarray(probes)))
        predicted = base0 + np.einsum("ncd,bd->bnc", Phi, probes - centre)
        scale = np.abs(base0) + np.einsum("ncd,d->nc", np.abs(Phi), radius)
        misfit = np.max(np.abs(actual - predicted), axis=0)
        if not np.all(np.isfinite(misfit)) or np.any(misfit > FIT_TOLERANCE * (1.0 + scale)):
            return None
        err = 10.0 * misfit + AFFINE_REL * (1.0 + scale)
        return AffineLoop(*(jnp.asarray(v) for v in (centre, base0, Phi, err)))


def affine_loop(mission: Mission, theta: Theta, *, seed: int = 0) -> AffineLoop | None:
    """Phi and c of the base table over the chi box, or None if the loop is not affine."""
    if not structurally_affine(mission):
        return None
    return AffineFitter(mission)(theta, seed=seed)
