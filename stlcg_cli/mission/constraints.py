"""Hard constraints and quadratic costs of a mission, as functions of a rollout's signal table.

A constraint ``lo <= expr <= hi`` over the window of steps ``first..last`` has, at step k, the
margin ``min(expr_k - lo, hi - expr_k)`` (one side only when the other is open) and +inf
outside its window; its margin is the minimum over the window (exact), or a soft minimum
``-(1/k) log sum exp(-k m)`` (smooth: never above the exact one, at most ``log(n)/k`` below
it for a window of n steps). A constraint holds when its margin is >= 0.
"""

from __future__ import annotations

from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np

from ..stl import ast
from ..stl.expressions import compile_expression
from .model import Mission

TableFn = Callable[[jax.Array], jax.Array]


def constraint_names(mission: Mission) -> list[str]:
    """The mission's constraint names, in file order."""
    return list(mission.constraints)


def constraint_values_fn(mission: Mission, names: list[str]) -> TableFn:
    """table (N, columns) -> (n_constraints, N): each constraint's expression at every step
    (the value its bounds apply to, not the margin).

    ``names`` are the table's column names (``simulate.table_names``). Constraints on a bare
    signal (a fleet's ``r1.px`` ... ``r32.px``) are read by one gather, so the program does
    not grow with their number; the others are computed one by one.
    """
    index = {name: i for i, name in enumerate(names)}
    n = mission.steps + 1
    cons = list(mission.constraints.values())
    exprs = [compile_expression(c.expr, index, text=c.text, source=mission.source)
             for c in cons]
    signals = [(i, c.expr.name) for i, c in enumerate(cons) if isinstance(c.expr, ast.Name)]
    bare = [i for i, _ in signals]
    other = sorted(set(range(len(cons))) - set(bare))
    columns = np.asarray([index[name] for _, name in signals], dtype=np.int64)
    # row j of the result is row order[j] of [gathered rows; other rows]
    order = np.argsort(np.asarray(bare + other, dtype=np.int64), kind="stable")

    def values(table: jax.Array) -> jax.Array:
        if not exprs:
            return jnp.zeros((0, n), table.dtype)
        rows = [jnp.broadcast_to(exprs[i](table), (n,)) for i in other]
        if not bare:
            return jnp.stack(rows)
        gathered = jnp.transpose(table[:, columns])
        if not rows:
            return gathered
        return jnp.concatenate([gathered, jnp.stack(rows)])[order]

    return values


def constraint_traces_fn(mission: Mission, names: list[str]) -> TableFn:
    """table (N, columns) -> (n_constraints, N) per-step margins, +inf outside each window.

    ``names`` are the table's column names (``simulate.table_names``).
    """
    n = mission.steps + 1
    values_of = constraint_values_fn(mission, names)
    cons = list(mission.constraints.values())
    steps = np.arange(n)
    windows = np.stack([(steps >= c.first) & (steps <= c.last) for c in cons]) if cons else (
        np.zeros((0, n), bool))
    has_lo = np.asarray([[c.lo is not None] for c in cons], bool).reshape(-1, 1)
    has_hi = np.asarray([[c.hi is not None] for c in cons], bool).reshape(-1, 1)
    lo = np.asarray([[0.0 if c.lo is None else c.lo] for c in cons]).reshape(-1, 1)
    hi = np.asarray([[0.0 if c.hi is None else c.hi] for c in cons]).reshape(-1, 1)

    def traces(table: jax.Array) -> jax.Array:
        if not cons:
            return jnp.zeros((0, n), table.dtype)
        value = values_of(table)
        # an open side is +inf, so min() keeps the other: the one-sided margin exactly
        below = jnp.where(has_lo, value - jnp.asarray(lo, value.dtype), jnp.inf)
        above = jnp.where(has_hi, jnp.asarray(hi, value.dtype) - value, jnp.inf)
        margin = jnp.minimum(below, above)
        return jnp.where(jnp.asarray(windows), margin, jnp.inf)

    return traces


def margins(traces: jax.Array, smoothing: float | None = None) -> jax.Array:
    """(n_constraints,) margin of each constraint: the minimum over its window, exact or soft."""
    if smoothing is None:
        return jnp.min(traces, axis=-1)
    k = float(smoothing)
    finite = jnp.isfinite(traces)
    scaled = jnp.where(finite, -k * traces, -jnp.inf)
    return -jax.nn.logsumexp(scaled, axis=-1) / k


def quadratic_terms(mission: Mission, states: jax.Array, inputs: jax.Array) -> jax.Array:
    """(state, input, terminal) quadratic cost terms of one rollout (see ``model.Cost``)."""
    cost = mission.cost
    model = mission.model
    dt = mission.dt
    dtype = states.dtype
    q = jnp.asarray([cost.state_weights.get(s, 0.0) for s in model.states], dtype)
    p = jnp.asarray([cost.terminal_weights.get(s, 0.0) for s in model.states], dtype)
    r = jnp.asarray([cost.state_targets.get(s, 0.0) for s in model.states], dtype)
    s = jnp.asarray([cost.input_weights.get(u, 0.0) for u in model.inputs], dtype)
    err = states - r[None]  # (N + 1, n)
    state = dt * jnp.sum(q[None] * err[:-1] ** 2)
    control = dt * jnp.sum(s[None] * inputs[:-1] ** 2)
    terminal = jnp.sum(p * err[-1] ** 2)
    return jnp.stack([state, control, terminal])


__all__ = ["constraint_names", "constraint_traces_fn", "margins", "quadratic_terms"]
