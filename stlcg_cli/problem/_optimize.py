"""The inner optimiser over theta: projected Adam in one jitted ``lax.scan``.

The loss over the example set is one vmapped evaluation; the example set is a fixed-size
buffer with a mask, so adding counterexamples never changes a shape and never recompiles.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple, TypeAlias

import jax
import jax.numpy as jnp
import optax

from ..choices import Objective
from ..jaxsetup import loop_options
from ..lowerings import register_output
from ..mission.spaces import Theta
from ._problem import Problem

OBJECTIVES = tuple(o.value for o in Objective)


class ThetaResult(NamedTuple):
    theta: Theta  # the best iterate (lowest loss) seen
    loss: jax.Array  # its loss
    losses: jax.Array  # the loss at every iteration


register_output(ThetaResult, "stlplan.ThetaResult")  # kept lowerings return it (``_lowerings``)


#: A compiled (theta0, examples, mask, step) -> ThetaResult (see ``make_theta_optimizer``).
SteppedOptimizerFn: TypeAlias = Callable[[Theta, jax.Array, jax.Array, jax.Array], ThetaResult]

#: The projected-Adam scan's carry: (theta, Adam state, best iterate, its loss).
_Carry: TypeAlias = tuple[Theta, optax.OptState, Theta, jax.Array]


def example_loss(
    problem: Problem, objective: str, temperature: float
) -> Callable[[Theta, jax.Array, jax.Array], jax.Array]:
    """Loss of theta over a masked buffer of examples: the mean of J, or a soft worst case
    (1/beta) log mean exp(beta J) that weighs the hardest examples most; plus, with hard
    constraints, mu times the constraint violation summed over the examples (an exact penalty:
    not averaged, so each violating example weighs mu whatever the number of examples)."""
    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {OBJECTIVES}, got {objective!r}")
    constrained = problem.has_constraints
    if constrained:
        terms = jax.vmap(problem.cost_and_violation, in_axes=(None, 0))
    else:
        costs = jax.vmap(problem.cost, in_axes=(None, 0))
    mu = problem.constraint_weight

    def loss(theta: Theta, examples: jax.Array, mask: jax.Array) -> jax.Array:
        if constrained:
            J, V = terms(theta, examples)
        else:
            J = costs(theta, examples)
        return combine_examples(J, V if constrained else None, mask, objective, temperature, mu)

    return loss


def combine_examples(J: jax.Array, V: jax.Array | None, mask: jax.Array, objective: str,
                     temperature: float, mu: float) -> jax.Array:
    """The example loss from per-example costs J and violations V (None: no constraints):
    the masked mean of J or its soft worst case, plus mu times the summed violation."""
    count = jnp.maximum(mask.astype(J.dtype).sum(), 1.0)
    if objective == "mean":
        value = jnp.sum(jnp.where(mask, J, 0.0)) / count
    else:
        scaled = jnp.where(mask, temperature * J, -jnp.inf)
        value = (jax.nn.logsumexp(scaled) - jnp.log(count)) / temperature
    if V is not None:
        value = value + mu * jnp.sum(jnp.where(mask, V, 0.0))
    return value


def make_theta_optimizer(
    problem: Problem,
    *,
    iterations: int,
    learning_rate: float,
    objective: str = "mean",
    temperature: float = 10.0,
) -> jax.stages.Wrapped:
    """A jitted (theta0, examples, mask, step) -> ThetaResult minimising the example loss in
    the box (a ``jax.stages.Wrapped``, so the planner can lower and compile it ahead of time).
    ``step`` scales every Adam update (1: the learning rate as given), traced, so that a
    smaller step needs no second program."""
    loss = example_loss(problem, objective, temperature)
    lower, upper = problem.theta_bounds()
    run = projected_adam(loss, lower, upper, iterations=iterations, learning_rate=learning_rate)

    def optimise(theta0: Theta, examples: jax.Array, mask: jax.Array,
                 step: jax.Array) -> ThetaResult:
        return run(theta0, examples, mask, scale=step)

    return jax.jit(optimise, compiler_options=loop_options())


def projected_adam(
    loss: Callable[..., jax.Array],
    lower: Theta,
    upper: Theta,
    *,
    iterations: int,
    learning_rate: float,
) -> Callable[..., ThetaResult]:
    """(theta0, *args, scale=1) -> ThetaResult minimising loss(theta, *args) over the box
    [lower, upper] with Adam (cosine-decayed step, every update times ``scale``) and
    projection, as one ``lax.scan``; pure, not jitted (so it can be vmapped over theta0)."""
    schedule = optax.cosine_decay_schedule(learning_rate, iterations, alpha=0.05)
    optimizer = optax.adam(schedule)
    value_and_grad = jax.value_and_grad(loss)

    def run(theta0: Theta, *args: jax.Array, scale: jax.Array | float = 1.0) -> ThetaResult:
        state = optimizer.init(theta0)
        init_loss = loss(theta0, *args)

        def step(carry: _Carry, _: None) -> tuple[_Carry, jax.Array]:
            theta, opt_state, best, best_loss = carry
            value, grad = value_and_grad(theta, *args)
            grad = jax.tree.map(lambda g: jnp.where(jnp.isfinite(g), g, 0.0), grad)
            improved = value < best_loss
            best = jax.tree.map(lambda b, t: jnp.where(improved, t, b), best, theta)
            best_loss = jnp.where(improved, value, best_loss)
            # optax's Adam raises its decay rates (Python floats) to an int32 step count,
            # which strict dtype promotion refuses; its update is traced with the standard
            # rules (the program is the same either way)
            with jax.numpy_dtype_promotion("standard"):
                updates, opt_state = optimizer.update(grad, opt_state, theta)
            updates = jax.tree.map(lambda u: scale * u, updates)
            theta = optax.apply_updates(theta, updates)
            theta = jax.tree.map(jnp.clip, theta, lower, upper)
            return (theta, opt_state, best, best_loss), value

        carry = (theta0, state, theta0, init_loss)
        (theta, _, best, best_loss), losses = jax.lax.scan(step, carry, None, length=iterations)
        last = loss(theta, *args)
        final = jax.tree.map(lambda b, t: jnp.where(last < best_loss, t, b), best, theta)
        return ThetaResult(final, jnp.minimum(last, best_loss), losses)

    return run
