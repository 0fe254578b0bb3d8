"""A strong adversary: box corners, a space-filling sample, then batched local searches.

Candidates are scored by EXACT robustness; the local searches follow the gradient of the
smooth robustness (projected Adam in normalised box coordinates) and keep, for every start,
the iterate with the lowest exact robustness. Everything is vmapped and jitted with static
shapes, so repeated calls (one per planner round) never recompile.
"""

from __future__ import annotations

import time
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
    formulas: np.ndarray  # exact robustness of each named formula at the worst chi
    rho_nominal: float  # exact robustness at the nominal chi
    effort_nominal: float  # effort at the nominal chi
    evaluated: int  # chi evaluated exactly (samples plus every local-search iterate)
    seconds: float


class Falsifier:
    """The compiled adversary for one problem and settings: one jitted search per call."""

    def __init__(self, problem: Problem, settings: FalsifySettings = FalsifySettings()) -> None:
        self.problem = problem
        self.settings = settings
        lower, upper = problem.chi_lower, problem.chi_upper
        width = upper - lower
        exact = jax.vmap(problem.rho_exact, in_axes=(None, 0))
        smooth_grad = jax.vmap(jax.grad(problem.rho_smooth, argnums=1), in_axes=(None, 0))
        optimizer = optax.adam(settings.learning_rate)
        iterations = settings.iterations
        restarts = settings.restarts
        budget = settings.budget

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

        def lowest_first(rho: jax.Array) -> jax.Array:
            return jnp.argsort(jnp.where(jnp.isnan(rho), -jnp.inf, rho))

        def search(theta: Theta, cands: jax.Array, nominal: jax.Array):
            rho = exact(theta, cands)
            order = lowest_first(rho)
            # the worst `restarts` samples (repeats of the worst if the budget is smaller)
            picks = order[jnp.minimum(jnp.arange(restarts), budget - 1)]
            local_chi, local_rho = local(theta, cands[picks])
            all_chi = jnp.concatenate([cands, local_chi])
            all_rho = jnp.concatenate([rho, local_rho])
            worst = lowest_first(all_rho)[0]
            chi = all_chi[worst]
            return (
                chi,
                all_rho[worst],
                problem.rho_smooth(theta, chi),
                problem.formulas_exact(theta, chi),
                problem.rho_exact(theta, nominal),
                problem.effort(theta, nominal),
            )

        self._search = jax.jit(search)

    def warm_up(self, theta: Theta) -> None:
        """Compile the search now, without running it (timings separate the two)."""
        dtype = next(iter(theta.values())).dtype
        d = self.problem.chi.size
        self._search = self._search.lower(
            theta, jnp.zeros((self.settings.budget, d), dtype), jnp.zeros((d,), dtype)
        ).compile()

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
        nominal = jnp.asarray(self.problem.chi.nominal, dtype)
        chi, rho, rho_smooth, formulas, rho_nominal, effort_nominal = self._search(
            theta, cands, nominal
        )
        return FalsifyResult(
            chi=np.asarray(chi),
            rho=float(rho),
            rho_smooth=float(rho_smooth),
            formulas=np.asarray(formulas),
            rho_nominal=float(rho_nominal),
            effort_nominal=float(effort_nominal),
            evaluated=int(s.budget + s.restarts * (s.iterations + 1)),
            seconds=time.perf_counter() - start,
        )
