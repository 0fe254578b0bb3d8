"""Sound interval propagation through a model's step function, for non-affine closed loops.

``interval_eval_jaxpr`` interprets a jaxpr with interval values: every primitive has an
inclusion rule (arithmetic and elementary functions from ``inclusion``; data movement such as
slice, stack or broadcast applied to both bounds; matrix products in midpoint-radius form);
equations whose inputs are all exact are evaluated as they are. A primitive without a rule is
refused with a SpecError ("cannot bound primitive ..."), never guessed. ``interval_rollout_fn``
runs the mission's closed loop on intervals in one ``lax.scan``: the states' bounds at every
step, for chi anywhere in a box. Such bounds may be loose (the wrapping effect); a loose bound
gives an inconclusive certificate, never a wrong one.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, NamedTuple, TypeAlias

import jax
import jax.numpy as jnp
import numpy as np
from jax.extend import core
from jax.typing import ArrayLike

from ..errors import SpecError
from ..mission.model import Mission
from ..mission.simulate import actuator_bounds, per_step, reference_lookup
from ..mission.spaces import Theta, design_space, exogenous_space
from ..problem import Pair
from ..problem import inclusion as iv


class IV(NamedTuple):
    """An interval value inside the interpreter: lo <= x <= hi elementwise."""

    lo: jax.Array
    hi: jax.Array


#: A value inside the interpreter: exact (an array, or a literal's scalar) or an interval.
Operand: TypeAlias = IV | ArrayLike
#: An equation's parameters, as JAX stores them (each primitive has its own).
Params: TypeAlias = dict[str, Any]
#: An interpreter rule: (primitive, operands, parameters) -> the interval of the result.
Rule: TypeAlias = Callable[[core.Primitive, Sequence[Operand], Params], IV]


def _pair(x: Operand) -> IV:
    return x if isinstance(x, IV) else IV(jnp.asarray(x), jnp.asarray(x))


def _lift(fn: Callable[..., Pair]) -> Callable[..., IV]:
    """An elementwise inclusion function (one interval per operand) as an interpreter rule."""

    def rule(*args: Operand, **params: object) -> IV:
        del params
        pairs = [(p.lo, p.hi) for p in map(_pair, args)]
        return IV(*fn(*pairs))

    return rule


def _structural(primitive: core.Primitive, args: Sequence[Operand], params: Params) -> IV:
    """Data movement (and other monotone non-decreasing maps): apply to each bound."""
    pairs = [_pair(a) for a in args]
    return IV(
        primitive.bind(*(p.lo for p in pairs), **params),
        primitive.bind(*(p.hi for p in pairs), **params),
    )


def _monotone_padded(primitive: core.Primitive, args: Sequence[Operand], params: Params) -> IV:
    """A monotone non-decreasing map with rounding (sums): each bound, padded."""
    out = _structural(primitive, args, params)
    first = _pair(args[0])
    scale = primitive.bind(iv.magnitude((first.lo, first.hi)), **params)
    return IV(*iv.pad(out.lo, out.hi, scale))


def _dot_general(primitive: core.Primitive, args: Sequence[Operand], params: Params) -> IV:
    """Midpoint-radius product: (ca +- ra)(cb +- rb) in ca cb +- (|ca| rb + ra |cb| + ra rb)."""
    a, b = (_pair(x) for x in args)
    ca, ra = 0.5 * (a.lo + a.hi), 0.5 * (a.hi - a.lo)
    cb, rb = 0.5 * (b.lo + b.hi), 0.5 * (b.hi - b.lo)
    ra = ra + iv.REL * jnp.abs(ca)  # the midpoint itself is rounded
    rb = rb + iv.REL * jnp.abs(cb)
    centre = primitive.bind(ca, cb, **params)
    spread = (
        primitive.bind(jnp.abs(ca), rb, **params)
        + primitive.bind(ra, jnp.abs(cb), **params)
        + primitive.bind(ra, rb, **params)
    )
    scale = primitive.bind(jnp.abs(ca), jnp.abs(cb), **params)
    return IV(*iv.pad(centre - spread, centre + spread, scale + spread))


def _select_n(primitive: core.Primitive, args: Sequence[Operand], params: Params) -> IV:
    which, *cases = args
    if isinstance(which, IV):  # unknown branch: the union of all cases
        pairs = [_pair(c) for c in cases]
        lo = pairs[0].lo
        hi = pairs[0].hi
        for p in pairs[1:]:
            lo, hi = jnp.minimum(lo, p.lo), jnp.maximum(hi, p.hi)
        shape = jnp.broadcast_shapes(jnp.shape(which.lo), jnp.shape(lo))
        return IV(jnp.broadcast_to(lo, shape), jnp.broadcast_to(hi, shape))
    pairs = [_pair(c) for c in cases]
    return IV(
        primitive.bind(which, *(p.lo for p in pairs), **params),
        primitive.bind(which, *(p.hi for p in pairs), **params),
    )


def _integer_pow(primitive: core.Primitive, args: Sequence[Operand], params: Params) -> IV:
    del primitive
    base = _pair(args[0])
    return IV(*iv.integer_power((base.lo, base.hi), int(params["y"])))


def _max_min(fn: Callable[..., Pair]) -> Rule:
    def rule(primitive: core.Primitive, args: Sequence[Operand], params: Params) -> IV:
        del primitive, params
        pairs = [(p.lo, p.hi) for p in map(_pair, args)]
        return IV(*fn(*pairs))

    return rule


_ELEMENTWISE: dict[str, Callable[..., IV]] = {
    "add": _lift(iv.add),
    "sub": _lift(iv.sub),
    "mul": _lift(iv.mul),
    "div": _lift(iv.div),
    "neg": _lift(iv.neg),
    "sin": _lift(iv.sin),
    "cos": _lift(iv.cos),
    "sqrt": _lift(iv.sqrt),
    "exp": _lift(iv.exp),
    "log": _lift(iv.log),
    "abs": _lift(iv.absolute),
    "square": _lift(iv.square),
    "pow": _lift(iv.power),
}

_STRUCTURAL = {
    "slice", "squeeze", "stack", "concatenate", "broadcast_in_dim", "reshape", "transpose",
    "expand_dims", "convert_element_type", "copy", "copy_p", "rev", "reduce_max", "reduce_min",
    "cummax", "cummin", "pad", "dynamic_slice", "gather", "dynamic_update_slice", "sort",
}

_PADDED = {"reduce_sum", "cumsum"}

_RULES: dict[str, Rule] = {
    "dot_general": _dot_general,
    "select_n": _select_n,
    "integer_pow": _integer_pow,
    "max": _max_min(iv.maximum),
    "min": _max_min(iv.minimum),
}

#: Primitives whose index operands must be exact (their data operands may be intervals).
_INDEX_OPERANDS: dict[str, Sequence[int]] = {
    "dynamic_slice": range(1, 64), "gather": (1,), "dynamic_update_slice": range(2, 64),
}


def _inner_jaxpr(name: str, params: Params, keys: tuple[str, str]) -> core.ClosedJaxpr:
    """The closed jaxpr a call-like primitive runs (the first of ``keys`` that holds one)."""
    for key in keys:
        inner = params.get(key)
        if isinstance(inner, core.ClosedJaxpr):
            return inner
    raise SpecError(f"cannot bound primitive '{name}': it holds no closed jaxpr")


def _apply(eqn: core.JaxprEqn, args: list[Operand]) -> list[Operand]:
    name = eqn.primitive.name
    params = dict(eqn.params)
    if name in ("jit", "pjit", "closed_call", "core_call", "remat", "checkpoint"):
        return interval_eval_jaxpr(_inner_jaxpr(name, params, ("jaxpr", "call_jaxpr")), *args)
    if name in ("custom_jvp_call", "custom_vjp_call", "custom_vjp_call_jaxpr"):
        inner = _inner_jaxpr(name, params, ("call_jaxpr", "fun_jaxpr"))
        return interval_eval_jaxpr(inner, *args)
    if name in _ELEMENTWISE:
        return [_ELEMENTWISE[name](*args)]
    if name in _RULES:
        return [_RULES[name](eqn.primitive, args, params)]
    if name in _STRUCTURAL or name in _PADDED:
        for i in _INDEX_OPERANDS.get(name, ()):
            if i < len(args) and isinstance(args[i], IV):
                raise SpecError(f"cannot bound primitive '{name}' with an uncertain index")
        if name == "sort" and len(args) > 1:  # monotone for one operand only
            raise SpecError("cannot bound primitive 'sort' with several operands")
        if name in _PADDED:
            return [_monotone_padded(eqn.primitive, args, params)]
        return [_structural(eqn.primitive, args, params)]
    raise SpecError(
        f"cannot bound primitive '{name}' in the dynamics: certify supports models built from "
        "arithmetic, sin, cos, sqrt, exp, log, powers, matrix products and array reshaping"
    )


def interval_eval_jaxpr(closed: core.ClosedJaxpr, *args: Operand) -> list[Operand]:
    """Evaluate a closed jaxpr on a mix of exact arrays and ``IV`` intervals."""
    jaxpr = closed.jaxpr
    env: dict[core.Var, Operand] = {}

    def read(v: core.Var | core.Literal) -> Operand:
        if isinstance(v, core.Literal):
            value: Operand = v.val
            return value
        return env[v]

    for var, value in zip(jaxpr.constvars, closed.consts):
        env[var] = value
    for var, value in zip(jaxpr.invars, args):
        env[var] = value
    for eqn in jaxpr.eqns:
        invals = [read(v) for v in eqn.invars]
        if not any(isinstance(v, IV) for v in invals):
            out = eqn.primitive.bind(*invals, **eqn.params)
            outs = out if eqn.primitive.multiple_results else [out]
        else:
            outs = _apply(eqn, invals)
        for var, value in zip(eqn.outvars, outs):
            env[var] = value
    return [read(v) for v in jaxpr.outvars]


# ----------------------------------------------------------------------------- rollout


def matvec(M: jax.Array, x: tuple[jax.Array, jax.Array]) -> tuple[jax.Array, jax.Array]:
    """Bounds on M @ x for an exact matrix M and x in an interval (midpoint-radius)."""
    c, r = 0.5 * (x[0] + x[1]), 0.5 * (x[1] - x[0])
    r = r + iv.REL * jnp.abs(c)
    centre, spread = M @ c, jnp.abs(M) @ r
    return iv.pad(centre - spread, centre + spread, jnp.abs(M) @ jnp.abs(c) + spread)


def interval_rollout_fn(
    mission: Mission,
) -> Callable[[Theta, jax.Array, jax.Array], tuple[jax.Array, jax.Array]]:
    """(theta, chi_lo, chi_hi) -> bounds (lo, hi) on the base table (states, inputs, t), each
    (N, n_base).

    Sound for every chi in the box; the step is interpreted with ``interval_eval_jaxpr``.
    """
    model = mission.model
    space = exogenous_space(mission)
    d = mission.design
    steps, dt = mission.steps, mission.dt
    knots = design_space(mission).knots
    lookup = reference_lookup(steps, knots, d.knot_every, d.interpolation)
    n_state = len(space.state_index)
    n_param = len(space.param_names)
    fixed = {k: float(v) for k, v in mission.params.items()}
    x0_fixed = np.asarray([mission.initial_state[s] for s in model.states], float)

    def step_of(x: jax.Array, u: jax.Array, w: jax.Array, p: jax.Array) -> jax.Array:
        params = {k: jnp.asarray(v, x.dtype) for k, v in fixed.items()}
        for i, name in enumerate(space.param_names):
            params[name] = p[i]
        return model.discretize(params, dt)(x, u, w)

    n, m, n_w = len(model.states), len(model.inputs), len(model.disturbances)
    closed = jax.make_jaxpr(step_of)(
        jnp.zeros(n), jnp.zeros(m), jnp.zeros(n_w), jnp.zeros(n_param)
    )
    tracking = d.kind == "tracking"
    limits = actuator_bounds(mission)

    def rollout(theta: Theta, lo: jax.Array, hi: jax.Array) -> tuple[jax.Array, jax.Array]:
        dtype = lo.dtype
        refs: tuple[jax.Array, ...]
        if tracking:
            K = theta["K"]
            refs = (per_step(theta["u_ref"], lookup), per_step(theta["x_ref"], lookup))
        else:
            refs = (per_step(theta["u"], lookup),)

        def control(x: IV, ref: tuple[jax.Array, ...]) -> IV:
            if not tracking:
                return IV(ref[0], ref[0])
            dx = iv.sub((x.lo, x.hi), (ref[1], ref[1]))
            u = IV(*iv.sub((ref[0], ref[0]), matvec(K, dx)))
            if limits is None:
                return u
            # saturation is monotone: clipping both bounds encloses clip(u) exactly
            u_lo, u_hi = (jnp.asarray(v, u.lo.dtype) for v in limits)
            return IV(jnp.clip(u.lo, u_lo, u_hi), jnp.clip(u.hi, u_lo, u_hi))

        x_lo = jnp.asarray(x0_fixed, dtype)
        x_hi = jnp.asarray(x0_fixed, dtype)
        if n_state:
            idx = jnp.asarray(space.state_index)
            x_lo = x_lo.at[idx].set(lo[:n_state])
            x_hi = x_hi.at[idx].set(hi[:n_state])
        p = IV(lo[n_state:n_state + n_param], hi[n_state:n_state + n_param])
        head = n_state + n_param
        w_lo = jnp.zeros((steps, n_w), dtype)
        w_hi = jnp.zeros((steps, n_w), dtype)
        if space.disturbance_index:
            k = len(space.disturbance_index)
            cols = jnp.asarray(space.disturbance_index)
            w_lo = w_lo.at[:, cols].set(lo[head:].reshape(steps, k))
            w_hi = w_hi.at[:, cols].set(hi[head:].reshape(steps, k))

        def body(
            x: Pair, inputs: tuple[tuple[jax.Array, ...], jax.Array, jax.Array]
        ) -> tuple[Pair, tuple[jax.Array, jax.Array, jax.Array, jax.Array]]:
            ref, wl, wh = inputs
            state = IV(*x)
            u = control(state, ref)
            (out,) = interval_eval_jaxpr(closed, state, u, IV(wl, wh), p)
            nxt = _pair(out)
            return (nxt.lo, nxt.hi), (state.lo, state.hi, u.lo, u.hi)

        now = tuple(r[:steps] for r in refs)
        (xl, xh), (xs_lo, xs_hi, us_lo, us_hi) = jax.lax.scan(
            body, (x_lo, x_hi), (now, w_lo, w_hi)
        )
        u_last = control(IV(xl, xh), tuple(r[steps] for r in refs))
        t = (jnp.arange(steps + 1, dtype=dtype) * dt)[:, None]
        base_lo = jnp.concatenate([
            jnp.concatenate([xs_lo, xl[None]]), jnp.concatenate([us_lo, u_last.lo[None]]), t
        ], axis=1)
        base_hi = jnp.concatenate([
            jnp.concatenate([xs_hi, xh[None]]), jnp.concatenate([us_hi, u_last.hi[None]]), t
        ], axis=1)
        return base_lo, base_hi

    return rollout
