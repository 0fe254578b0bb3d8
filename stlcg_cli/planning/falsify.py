"""A strong adversary: box corners, a space-filling sample, then batched local searches.

Candidates are scored by EXACT robustness; the local searches follow the gradient of the
smooth robustness (projected Adam in normalised box coordinates) and keep, for every start,
the iterate with the lowest exact robustness. Everything is vmapped and jitted with static
shapes, so repeated calls (one per planner round) never recompile.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
import optax

from ..mission.spaces import Theta
from .problem import Problem, corners, latin_hypercube


@dataclass(frozen=True)
class FalsifySettings:
    """How hard the adversary looks: ``budget`` sampled chi (corners first, then a Latin
    hypercube), ``restarts`` local searches of ``iterations`` steps from the worst of them."""

    budget: int = 512
    corner_limit: int = 256
    restarts: int = 16
    iterations: int = 100
    learning_rate: float = 0.05


@dataclass(frozen=True)
class FalsifyResult:
    chi: np.ndarray  # the worst chi found
    rho: float  # its exact robustness
    rho_smooth: float
    evaluated: int  # chi evaluated exactly (samples plus every local-search iterate)
    seconds: float


class Falsifier:
    """The compiled adversary for one problem and settings."""

    def __init__(self, problem: Problem, settings: FalsifySettings = FalsifySettings()) -> None:
        self.problem = problem
        self.settings = settings
        lower, upper = problem.chi_lower, problem.chi_upper
        width = upper - lower
        exact = jax.vmap(problem.rho_exact, in_axes=(None, 0))
        smooth_grad = jax.vmap(jax.grad(problem.rho_smooth, argnums=1), in_axes=(None, 0))
        optimizer = optax.adam(settings.learning_rate)
        iterations = settings.iterations

        def local(theta: Theta, starts: jax.Array) -> tuple[jax.Array, jax.Array]:
            z0 = jnp.where(width > 0, (starts - lower) / jnp.where(width > 0, width, 1.0), 0.0)
            state = optimizer.init(z0)
            rho0 = exact(theta, starts)

            def step(carry, _):
                z, opt_state, best_chi, best_rho = carry
                chi = lower + z * width
                g = smooth_grad(theta, chi) * width
                g = jnp.where(jnp.isfinite(g), g, 0.0)
                updates, opt_state = optimizer.update(g, opt_state, z)
                z = jnp.clip(optax.apply_updates(z, updates), 0.0, 1.0)
                chi = lower + z * width
                rho = exact(theta, chi)
                better = rho < best_rho
                best_chi = jnp.where(better[:, None], chi, best_chi)
                best_rho = jnp.where(better, rho, best_rho)
                return (z, opt_state, best_chi, best_rho), None

            carry = (z0, state, starts, rho0)
            (_, _, best_chi, best_rho), _ = jax.lax.scan(step, carry, None, length=iterations)
            return best_chi, best_rho

        self._exact: Callable = jax.jit(exact)
        self._local: Callable = jax.jit(local)
        self._smooth = jax.jit(problem.rho_smooth)

    def warm_up(self, theta: Theta, rng_seed: int = 0) -> None:
        """Compile every jitted piece now (so that timings separate compile from search)."""
        self(theta, np.random.default_rng(rng_seed))

    def candidates(self, rng: np.random.Generator, extra: np.ndarray | None = None) -> np.ndarray:
        """The sampled chi: corners (all, or a random subset), nominal, a Latin hypercube."""
        s = self.settings
        space = self.problem.chi
        corner = corners(space, rng, min(s.corner_limit, s.budget))
        fixed = [corner, space.nominal[None]]
        if extra is not None and len(extra):
            fixed.append(np.asarray(extra, float).reshape(-1, space.size))
        head = np.concatenate(fixed)[: s.budget]
        rest = latin_hypercube(space, rng, s.budget - len(head))
        return np.concatenate([head, rest])

    def __call__(
        self, theta: Theta, rng: np.random.Generator, extra: np.ndarray | None = None
    ) -> FalsifyResult:
        """Search for the chi that minimises the exact robustness of ``theta``."""
        start = time.perf_counter()
        s = self.settings
        dtype = next(iter(theta.values())).dtype
        cands = jnp.asarray(self.candidates(rng, extra), dtype)
        rho = self._exact(theta, cands)
        restarts = min(s.restarts, cands.shape[0])
        order = jnp.argsort(jnp.where(jnp.isnan(rho), -jnp.inf, rho))
        starts = cands[order[:restarts]]
        if restarts < s.restarts:  # keep the compiled shape: pad with repeats of the worst
            starts = jnp.concatenate([starts, jnp.repeat(starts[:1], s.restarts - restarts, 0)])
        local_chi, local_rho = self._local(theta, starts)
        all_chi = jnp.concatenate([cands, local_chi])
        all_rho = jnp.concatenate([rho, local_rho])
        worst = int(jnp.argmin(jnp.where(jnp.isnan(all_rho), -jnp.inf, all_rho)))
        chi = np.asarray(all_chi[worst])
        return FalsifyResult(
            chi=chi,
            rho=float(all_rho[worst]),
            rho_smooth=float(self._smooth(theta, jnp.asarray(chi, dtype))),
            evaluated=int(cands.shape[0] + s.restarts * (s.iterations + 1)),
            seconds=time.perf_counter() - start,
        )
