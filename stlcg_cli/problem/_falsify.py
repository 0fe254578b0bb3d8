"""A strong adversary: box corners, a space-filling sample, then batched local searches.

Candidates are scored by EXACT robustness; the local searches follow the gradient of the
smooth robustness (projected Adam in normalised box coordinates) and keep, for every start,
the iterate with the lowest exact robustness. Everything is vmapped and jitted with static
shapes, so repeated calls (one per planner round) never recompile.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import NamedTuple, TypeAlias

import jax
import jax.numpy as jnp
import numpy as np
import optax

from ..jaxsetup import loop_options, put
from ..lowerings import compile_kept, register_output
from ..mission.spaces import Theta
from ._problem import Problem, corners, latin_hypercube


@dataclass(frozen=True)
class FalsifySettings:
    """How hard the adversary looks: ``budget`` sampled chi (corners first, then a Latin
    hypercube), ``restarts`` local searches of ``iterations`` steps from the worst of them
    for the spec, and ``constraint_restarts`` (default max(1, restarts // 4)) more for each
    hard constraint, from the samples where that constraint's margin is lowest. At most
    ``restarts // constraint_restarts`` constraints (at least one) are searched: with more,
    those of lowest margin over the samples. Every search evaluates every constraint at
    every iterate, so each constraint's worst margin is still the lowest over all of them."""

    budget: int = 512
    corner_limit: int = 256
    restarts: int = 16
    iterations: int = 100
    learning_rate: float = 0.05
    constraint_restarts: int | None = None

    def restarts_per_constraint(self) -> int:
        if self.constraint_restarts is not None:
            return int(self.constraint_restarts)
        return max(1, self.restarts // 4)


@dataclass(frozen=True)
class FalsifyResult:
    """What one falsifier run found: the worst chi for the spec and its exact robustness, the
    robustness of each named formula there, and each hard constraint's lowest margin."""

    chi: np.ndarray  # the worst chi found for the spec
    rho: float  # its exact robustness
    rho_smooth: float
    formulas: np.ndarray  # exact robustness of each named formula at the worst chi
    rho_nominal: float  # exact robustness at the nominal chi
    effort_nominal: float  # effort at the nominal chi
    evaluated: int  # chi evaluated exactly (samples plus every local-search iterate)
    seconds: float
    # Hard constraints, each searched on its own: the lowest exact margin found, the chi and
    # the time step where it occurs, and the margin at the nominal chi.
    constraint_names: tuple[str, ...] = ()
    constraint_margins: np.ndarray = field(default_factory=lambda: np.zeros(0))
    constraint_chis: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    constraint_steps: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    constraints_nominal: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #: Where the spec's local searches ended, lowest exact robustness first (R, d), and
    #: that robustness (R,): the runners-up of the worst case, other counterexamples.
    runner_chis: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    runner_rhos: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def constraints_hold(self) -> bool:
        """Whether every constraint held (margin >= 0) on every chi tried."""
        return bool(np.all(self.constraint_margins >= 0))

    @property
    def worst_margin(self) -> float:
        """The lowest constraint margin found (+inf without constraints)."""
        return float(np.min(self.constraint_margins)) if self.constraint_margins.size else (
            float("inf"))

    @property
    def robust(self) -> bool:
        """The spec's exact robustness > 0 and every constraint margin >= 0 on every chi tried."""
        return bool(self.rho > 0) and self.constraints_hold

    def violating_chis(self, count: int, tolerance: float) -> list[np.ndarray]:
        """Up to ``count`` chi to learn from: ``violating_chi``, then the runners-up that
        violate the spec, each more than ``tolerance`` from those already taken."""
        first = self.violating_chi()
        if first is None:
            return []
        out = [first]
        for chi, rho in zip(self.runner_chis, self.runner_rhos):
            if len(out) >= count:
                break
            if rho <= 0 and all(np.linalg.norm(chi - c) > tolerance for c in out):
                out.append(np.asarray(chi))
        return out

    def violating_chi(self) -> np.ndarray | None:
        """The chi to learn from: the spec's worst case if it fails, else the chi of the most
        violated constraint; None if the plan held."""
        if not self.rho > 0:
            return self.chi
        if not self.constraints_hold:
            return self.constraint_chis[int(np.argmin(self.constraint_margins))]
        return None


class _Found(NamedTuple):
    """What one compiled search returns (a pytree of arrays; see ``FalsifyResult``)."""

    chi: jax.Array  # (d,) the worst chi for the spec
    rho: jax.Array
    rho_smooth: jax.Array
    formulas: jax.Array
    rho_nominal: jax.Array
    effort_nominal: jax.Array
    margins: jax.Array  # (n_c,) each constraint's lowest margin
    chis: jax.Array  # (n_c, d) and where it occurs
    steps: jax.Array  # (n_c,) the time step of that margin
    nominal_margins: jax.Array  # (n_c,) the margins at the nominal chi
    runner_chis: jax.Array  # (restarts, d) the spec's local searches' ends, lowest first
    runner_rhos: jax.Array  # (restarts,)


register_output(_Found, "stlplan.Found")  # a kept lowering returns it (see ``_lowerings``)


#: The local searches' scan carry: (z, Adam state, best chi and best values per objective).
_Carry: TypeAlias = tuple[jax.Array, optax.OptState, jax.Array, jax.Array]


class Falsifier:
    """The compiled adversary for one problem and settings: one jitted search per call."""

    def __init__(self, problem: Problem, settings: FalsifySettings = FalsifySettings()) -> None:
        if problem.chi.size == 0:
            # nothing to search: one chi (of size 0), evaluated once
            settings = replace(settings, budget=1, restarts=1, iterations=1,
                               constraint_restarts=1)
        self.problem = problem
        self.settings = settings
        # the box in NumPy, put on the device once (no one-operation compiles)
        lower_np, upper_np = problem.chi.lower, problem.chi.upper
        width_np = upper_np - lower_np
        n_c = len(problem.constraint_names)
        exact = jax.vmap(problem.values_exact, in_axes=(None, 0))  # (B, 1 + n_c)

        def objective(theta: Theta, chi: jax.Array, j: jax.Array) -> jax.Array:
            return problem.values_smooth(theta, chi)[j]

        smooth_grad = jax.vmap(jax.grad(objective, argnums=1), in_axes=(None, 0, 0))
        optimizer = optax.adam(settings.learning_rate)
        iterations = settings.iterations
        restarts = settings.restarts
        per_constraint = settings.restarts_per_constraint()
        budget = settings.budget
        # which objective each local search follows: restarts for the spec, then
        # per_constraint for each searched constraint: every constraint where there are at
        # most restarts // per_constraint of them (in file order), else that many, those
        # with the lowest margin over the samples (a fleet's per-agent constraints would
        # otherwise multiply the searches by the number of agents)
        searched = min(n_c, max(1, restarts // per_constraint))
        chosen = searched < n_c
        goal = np.concatenate([np.zeros(restarts, int),
                               np.repeat(np.arange(1, searched + 1), per_constraint)])
        self._starts = len(goal)
        goal_j = put(goal)

        def nan_low(v: jax.Array) -> jax.Array:
            return jnp.where(jnp.isnan(v), -jnp.inf, v)

        # the box as rows, to broadcast against batches of chi (S, d)
        lower_row, width_row, wide_row = (put(lower_np[None]), put(width_np[None]),
                                          put((width_np > 0)[None]))

        def local(theta: Theta, starts: jax.Array, goal_j: jax.Array
                  ) -> tuple[jax.Array, jax.Array]:
            z0 = jnp.where(wide_row, (starts - lower_row) / jnp.where(wide_row, width_row, 1.0),
                           0.0)
            state = optimizer.init(z0)
            v0 = exact(theta, starts)  # (S, 1 + n_c)
            # every objective's best over the iterates of each start
            best_chi0 = jnp.broadcast_to(starts[:, None, :], (*v0.shape, starts.shape[1]))

            def step(carry: _Carry, _: None) -> tuple[_Carry, None]:
                z, opt_state, best_chi, best_v = carry
                chi = lower_row + z * width_row
                g = smooth_grad(theta, chi, goal_j) * width_row
                g = jnp.where(jnp.isfinite(g), g, 0.0)
                with jax.numpy_dtype_promotion("standard"):  # optax's Adam: see optimize.py
                    updates, opt_state = optimizer.update(g, opt_state, z)
                z = jnp.clip(optax.apply_updates(z, updates), 0.0, 1.0)
                chi = lower_row + z * width_row
                v = exact(theta, chi)
                better = v < best_v  # a NaN iterate is never kept
                best_chi = jnp.where(better[..., None], chi[:, None, :], best_chi)
                best_v = jnp.where(better, v, best_v)
                return (z, opt_state, best_chi, best_v), None

            carry = (z0, state, best_chi0, v0)
            (_, _, best_chi, best_v), _ = jax.lax.scan(step, carry, None, length=iterations)
            return best_chi, best_v  # (S, 1 + n_c, d), (S, 1 + n_c)

        def search(theta: Theta, cands: jax.Array, nominal: jax.Array) -> _Found:
            v = exact(theta, cands)  # (B, 1 + n_c)
            order = jnp.argsort(nan_low(v), axis=0)  # lowest first (NaN first), per objective
            rank = jnp.concatenate([
                jnp.minimum(jnp.arange(restarts), budget - 1),
                jnp.tile(jnp.minimum(jnp.arange(per_constraint), budget - 1), searched),
            ]).astype(int)
            goal = goal_j
            if chosen:  # the constraints with the lowest sampled margins, lowest first
                lowest = 1 + jnp.argsort(jnp.min(nan_low(v[:, 1:]), axis=0))[:searched]
                goal = jnp.concatenate([goal_j[:restarts],
                                        jnp.repeat(lowest, per_constraint)])
            picks = order[rank, goal]
            local_chi, local_v = local(theta, cands[picks], goal)
            # per objective: the lowest over the samples and every local search
            all_v = jnp.concatenate([v, local_v], axis=0)  # (B + S, 1 + n_c)
            all_chi = jnp.concatenate(
                [jnp.broadcast_to(cands[:, None, :], (*v.shape, cands.shape[1])), local_chi],
                axis=0,
            )
            worst = jnp.argmin(nan_low(all_v), axis=0)  # (1 + n_c,)
            cols = jnp.arange(1 + n_c)
            chis = all_chi[worst, cols]  # (1 + n_c, d)
            values = all_v[worst, cols]
            chi = chis[0]
            if n_c:
                traces = jax.vmap(problem.constraint_traces, in_axes=(None, 0))(theta, chis[1:])
                own = traces[jnp.arange(n_c), jnp.arange(n_c)]  # (n_c, N)
                steps = jnp.argmin(own, axis=-1)
            else:
                steps = jnp.zeros((0,), int)
            nominal_v = problem.values_exact(theta, nominal)
            spec_v = nan_low(local_v[:restarts, 0])
            ranked = jnp.argsort(spec_v)
            return _Found(
                chi,
                values[0],
                problem.rho_smooth(theta, chi),
                problem.formulas_exact(theta, chi),
                nominal_v[0],
                problem.effort(theta, nominal),
                values[1:],
                chis[1:],
                steps,
                nominal_v[1:],
                local_chi[:restarts, 0][ranked],
                spec_v[ranked],
            )

        self._jitted = jax.jit(search, compiler_options=loop_options())
        self._search: Callable[[Theta, jax.Array, jax.Array], _Found] = self._jitted

    def warm_up(self, theta: Theta, identity: str | None = None) -> None:
        """Compile the search now, without running it (timings separate the two); with an
        ``identity``, its lowering is kept between processes (``_lowerings.compile_kept``)."""
        dtype = next(iter(theta.values())).dtype
        d = self.problem.chi.size
        args = (theta, put(np.zeros((self.settings.budget, d)), dtype), put(np.zeros(d), dtype))
        self._search = compile_kept(self._jitted, args, identity, loop_options())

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
        """Search for the chi that minimises the exact robustness of ``theta`` (and, for each
        hard constraint, the chi that minimises its margin)."""
        start = time.perf_counter()
        s = self.settings
        dtype = next(iter(theta.values())).dtype
        cands = put(self.candidates(rng, extra), dtype)
        nominal = put(self.problem.chi.nominal, dtype)
        found = self._search(theta, cands, nominal)
        return FalsifyResult(
            chi=np.asarray(found.chi),
            rho=float(found.rho),
            rho_smooth=float(found.rho_smooth),
            formulas=np.asarray(found.formulas),
            rho_nominal=float(found.rho_nominal),
            effort_nominal=float(found.effort_nominal),
            evaluated=1 if self.problem.chi.size == 0 else int(
                s.budget + self._starts * (s.iterations + 1)),
            seconds=time.perf_counter() - start,
            constraint_names=tuple(self.problem.constraint_names),
            constraint_margins=np.asarray(found.margins, float),
            constraint_chis=np.asarray(found.chis, float),
            constraint_steps=np.asarray(found.steps, int),
            constraints_nominal=np.asarray(found.nominal_margins, float),
            runner_chis=np.asarray(found.runner_chis, float),
            runner_rhos=np.asarray(found.runner_rhos, float),
        )
