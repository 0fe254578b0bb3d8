"""The multi-start batch: the example loss at a runtime smoothing k, the worst-example exact
score, the compiled ``MultiStart`` program and the drawing of its starting designs."""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from ..jaxsetup import loop_options
from ..lowerings import lower
from ..mission.spaces import DesignSpace, Theta
from ..problem import Problem, ThetaChiFn, combine_examples, projected_adam
from ._settings import DRAWN_KINDS, NEAR, ExamplesFn, LossAtFn, SearchSettings


def loss_at(problem: Problem, objective: str, temperature: float) -> LossAtFn:
    """(theta, examples, mask, k) -> the planner's example loss (``optimize.example_loss``)
    with the spec's smooth robustness at k: the mean of J over the masked examples, or the
    soft worst case, plus mu times the hard constraints' violation summed over the examples."""
    if problem.cost_and_violation_at is None:
        raise ValueError("the problem has no cost_and_violation_at")
    terms = jax.vmap(problem.cost_and_violation_at, in_axes=(None, 0, None))
    mu = problem.constraint_weight
    constrained = problem.has_constraints

    def loss(theta: Theta, examples: jax.Array, mask: jax.Array, k: jax.Array) -> jax.Array:
        J, V = terms(theta, examples, k)
        return combine_examples(J, V if constrained else None, mask, objective, temperature, mu)

    return loss


def worst_example_fn(problem: Problem) -> ExamplesFn:
    """(theta, examples, mask) -> the exact robustness of theta, worst over the masked
    examples, and never above any hard constraint's exact margin there (NaN counts as -inf):
    positive only if the spec and every constraint hold on every example."""
    exact: ThetaChiFn
    if problem.has_constraints and problem.values_exact is not None:
        def combined(th: Theta, chi: jax.Array) -> jax.Array:
            v = problem.values_exact(th, chi)
            margin = jnp.min(v[1:])  # a constraint holds at margin >= 0 (the spec needs > 0)
            return jnp.where(margin >= 0, v[0], jnp.minimum(v[0], margin))

        exact = jax.vmap(combined, in_axes=(None, 0))
    else:
        exact = jax.vmap(problem.rho_exact, in_axes=(None, 0))

    def worst(theta: Theta, examples: jax.Array, mask: jax.Array) -> jax.Array:
        rho = exact(theta, examples)
        rho = jnp.where(jnp.isnan(rho), -jnp.inf, rho)
        return jnp.min(jnp.where(mask, rho, jnp.inf))

    return worst


class MultiStart:
    """The compiled batch program: (starts, examples, mask, ks) -> (optimised starts, scores).

    Every start runs one projected-Adam scan per continuation stage (k traced, so one program
    serves every stage and every call); the batch is vmapped, the stages a ``lax.scan``.
    """

    def __init__(self, problem: Problem, settings: SearchSettings) -> None:
        loss = loss_at(problem, settings.objective, settings.temperature)
        lower, upper = problem.theta_bounds()
        run = projected_adam(loss, lower, upper, iterations=int(settings.iterations),
                             learning_rate=settings.learning_rate)
        batched = jax.vmap(run, in_axes=(0, None, None, None))
        worst = jax.vmap(worst_example_fn(problem), in_axes=(0, None, None))

        def program(starts: Theta, examples: jax.Array, mask: jax.Array,
                    ks: jax.Array) -> tuple[Theta, jax.Array]:
            def stage(thetas: Theta, k: jax.Array) -> tuple[Theta, None]:
                return batched(thetas, examples, mask, k).theta, None

            final, _ = jax.lax.scan(stage, starts, ks)
            return final, worst(final, examples, mask)

        self._program = jax.jit(program, compiler_options=loop_options())
        self._compiled: Any = None

    def __call__(self, starts: Theta, examples: jax.Array, mask: jax.Array,
                 ks: jax.Array) -> tuple[Theta, np.ndarray]:
        args = (starts, examples, mask, ks)
        if self._compiled is None:  # traced under the process's tracing lock
            self._compiled = lower(self._program, args).compile()
        final, scores = self._compiled(*args)
        return final, np.asarray(scores)


def draw_starts(
    design: DesignSpace, theta0: Theta, count: int, rng: np.random.Generator,
    *, include_init: bool = True,
) -> tuple[dict[str, np.ndarray], list[str]]:
    """``count`` starting designs stacked along a new first axis, and the kind of each.

    The first is the initial design (if ``include_init``); the others cycle through
    ``random`` (every entry uniform in its box), ``constant`` (one uniform row held at every
    knot) and ``near`` (the initial design plus a uniform step of up to 10 % of the box). A
    tracking design's gain K stays at its initial value (a random gain rarely stabilises).
    Infinite box sides are replaced by the initial value plus or minus 1.
    """
    kinds = (["init"] if include_init else []) + [
        DRAWN_KINDS[i % len(DRAWN_KINDS)] for i in range(count - int(include_init))]
    out: dict[str, np.ndarray] = {}
    for key, value in theta0.items():
        init = np.asarray(value, float)
        lo = np.where(np.isfinite(design.lower[key]), design.lower[key], init - 1.0)
        hi = np.where(np.isfinite(design.upper[key]), design.upper[key], init + 1.0)
        rows: list[np.ndarray] = []
        for kind in kinds:
            if kind == "init" or key == "K":
                rows.append(init)
            elif kind == "random":
                rows.append(rng.uniform(lo, hi))
            elif kind == "constant":
                row = rng.uniform(lo[0], hi[0])
                rows.append(np.clip(np.broadcast_to(row, init.shape), lo, hi))
            else:
                step = rng.uniform(-NEAR, NEAR, size=init.shape) * (hi - lo)
                rows.append(np.clip(init + step, lo, hi))
        out[key] = np.stack(rows)
    return out, kinds

