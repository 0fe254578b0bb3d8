"""Simulate a mission's design under exogenous parameters, and score it with the spec.

``rollout_fn(mission)`` returns one jit/vmap/grad-able function (theta, chi) -> Rollout; the
time loop is a single ``lax.scan``. ``robustness_fn`` composes it with the compiled spec.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import DTypeLike

from ..dynamics.base import Step
from ..dynamics.product import Group
from ..jaxsetup import put
from ..lowerings import KeptOnce
from ..stl import ast
from ..stl.compile import compile_formula, compile_smooth_formula
from ..stl.expressions import compile_expression
from ._fleet_rollout import GroupMatrices, fleet_groups, fleet_states, group_matrices
from .model import Mission
from .spaces import ExogenousSpace, Theta, design_space, exogenous_space, split_chi


class Rollout(NamedTuple):
    """One simulated trajectory: T + 1 samples of states, inputs and the signal table."""

    states: jax.Array  # (T + 1, n)
    inputs: jax.Array  # (T + 1, m): u_k, the last one the control law at x_T
    table: jax.Array  # (T + 1, len(table_names(mission)))


def table_names(mission: Mission) -> list[str]:
    """Columns of the signal table: states, inputs, t, then the declared signals."""
    model = mission.model
    return [*model.states, *model.inputs, "t", *mission.signals]


#: Static (index, index, weight) arrays: each step's reference from the knots.
Lookup = tuple[np.ndarray, np.ndarray, np.ndarray]


def reference_lookup(steps: int, knots: int, knot_every: int, interpolation: str) -> Lookup:
    """Static (index, index, weight) arrays giving each step's reference from the knots."""
    k = np.arange(steps + 1)
    if interpolation == "linear":
        i0 = np.minimum(k // knot_every, knots - 1)
        i1 = np.minimum(i0 + 1, knots - 1)
        frac = (k - i0 * knot_every) / knot_every
        frac = np.where(i0 == i1, 0.0, frac)
    else:
        i0 = np.minimum(k // knot_every, knots - 1)
        i1 = i0
        frac = np.zeros(steps + 1)
    return i0, i1, frac


def per_step(knot_values: jax.Array, lookup: Lookup) -> jax.Array:
    i0, i1, frac = lookup
    w = jnp.asarray(frac, knot_values.dtype)[:, None]
    return (1 - w) * knot_values[i0] + w * knot_values[i1]


#: Gradient through a saturated input, as a fraction of the unsaturated one (see ``saturate``).
SATURATION_LEAK = 0.1


def saturate(u: jax.Array, lo: jax.Array, hi: jax.Array) -> jax.Array:
    """clip(u, lo, hi) exactly in value; where u is clipped the gradient is SATURATION_LEAK
    (a straight-through estimate, not the zero of jnp.clip), so an optimiser still learns how
    a saturated command would act once back in range."""
    clipped = jnp.clip(u, lo, hi)
    outside = (u < lo) | (u > hi)
    leak = SATURATION_LEAK * (u - jax.lax.stop_gradient(u))
    return clipped + jnp.where(outside, leak, 0.0)


def actuator_bounds(mission: Mission) -> tuple[np.ndarray, np.ndarray] | None:
    """(lo, hi) per input of a tracking design's actuator limits (+-inf where unlimited), or
    None without limits."""
    limits = mission.design.actuator_limits
    if mission.design.kind != "tracking" or not limits:
        return None
    inputs = mission.model.inputs
    lo = np.array([limits.get(u, (-np.inf, np.inf))[0] for u in inputs], float)
    hi = np.array([limits.get(u, (-np.inf, np.inf))[1] for u in inputs], float)
    return lo, hi


def rollout_fn(mission: Mission) -> Callable[[Theta, jax.Array], Rollout]:
    """(theta, chi) -> Rollout for this mission; pure, jit/vmap/grad-able.

    A tracking design with ``actuator_limits`` applies u = clip(u_ref - K (x - x_ref), lo, hi)
    inside the loop (the table's input columns hold the applied, saturated input).
    """
    model = mission.model
    space = exogenous_space(mission)
    design = design_space(mission)
    d = mission.design
    steps, dt = mission.steps, mission.dt
    lookup = reference_lookup(steps, design.knots, d.knot_every, d.interpolation)
    names = table_names(mission)
    index = {name: i for i, name in enumerate(names)}
    signal_fns = [
        compile_expression(expr, index, text=mission.signal_texts.get(name), source=mission.source)
        for name, expr in mission.signals.items()
    ]
    tracking = d.kind == "tracking"
    limits = actuator_bounds(mission)
    constant: tuple[jax.Array, ...] | None = None
    if not space.param_names and model.linear is not None and not mission.agents:
        # Parameters outside chi are constants: compute the exact discretisation once, in
        # one small compiled program, instead of tracing a matrix exponential into every
        # rollout (which costs seconds of XLA compile time per program).
        fixed = {k: put(v) for k, v in mission.params.items()}
        linear = model.linear
        built_in = (getattr(linear, "__module__", "") or "").startswith("stlcg_cli.")
        constant = tuple(KeptOnce(lambda p: linear(p, dt),
                                  f"linear {model.id} dt={dt!r}" if built_in else None)(fixed))

    def matrices(params: dict[str, jax.Array], dtype: DTypeLike) -> tuple[jax.Array, ...]:
        if constant is None:
            if model.linear is None:
                raise TypeError(f"model '{model.id}' is not linear")
            return tuple(jnp.asarray(m, dtype) for m in model.linear(params, dt))
        return tuple(jnp.asarray(np.asarray(m), dtype) for m in constant)

    def discretized(params: dict[str, jax.Array], dtype: DTypeLike) -> Step:
        if constant is None:
            return model.discretize(params, dt)
        A, B, E = matrices(params, dtype)
        return lambda x, u, w: A @ x + B @ u + E @ w

    # A linear model without saturation has an affine closed loop x_{k+1} = Phi x_k + d_k:
    # simulated in blocks (see ``affine_states``), several times faster under grad than a
    # step-by-step scan.
    affine = model.linear is not None and limits is None
    # A fleet of linear agents: the same, agent by agent (``_fleet_rollout``).
    groups = fleet_groups(mission) if mission.agents and affine else None
    fleet_matrices = (None if groups is None
                      else _fleet_matrices_fn(mission, groups, bool(space.param_names)))

    def rollout(theta: Theta, chi: jax.Array) -> Rollout:
        x0, params, w = split_chi(mission, space, chi)
        step = discretized(params, chi.dtype)
        if tracking:
            K = theta["K"]
            u_ref = per_step(theta["u_ref"], lookup)
            x_ref = per_step(theta["x_ref"], lookup)

            def control(x: jax.Array, ref: tuple[jax.Array, ...]) -> jax.Array:
                u = ref[0] - K @ (x - ref[1])
                if limits is None:
                    return u
                return saturate(u, jnp.asarray(limits[0], u.dtype),
                                jnp.asarray(limits[1], u.dtype))

            refs: tuple[jax.Array, ...] = (u_ref, x_ref)
        else:
            u_plan = per_step(theta["u"], lookup)

            def control(x: jax.Array, ref: tuple[jax.Array, ...]) -> jax.Array:
                del x
                return ref[0]

            refs = (u_plan,)

        def body(
            x: jax.Array, inputs: tuple[tuple[jax.Array, ...], jax.Array]
        ) -> tuple[jax.Array, tuple[jax.Array, jax.Array]]:
            ref, w_k = inputs
            u = control(x, ref)
            return step(x, u, w_k), (x, u)

        if groups is not None and fleet_matrices is not None:
            mats = fleet_matrices(params, chi.dtype)
            if tracking:
                states = fleet_states(groups, mats, x0, refs[0], w, affine_states,
                                      K=theta["K"], x_ref=refs[1])
                inputs = refs[0] - (states - refs[1]) @ theta["K"].T
            else:
                states = fleet_states(groups, mats, x0, refs[0], w, affine_states)
                inputs = refs[0]
        elif affine:
            A, B, E = matrices(params, chi.dtype)
            if tracking:
                K = theta["K"]
                Phi = A - B @ K
                drive = (refs[0][:steps] + refs[1][:steps] @ K.T) @ B.T + w @ E.T
            else:
                Phi = A
                drive = refs[0][:steps] @ B.T + w @ E.T
            states = affine_states(Phi, x0, drive)
            inputs = refs[0] - (states - refs[1]) @ theta["K"].T if tracking else refs[0]
        else:
            # Per-step references and disturbances enter as scanned inputs, not indexed
            # inside the body: indexing there turns into a full-size scatter per step
            # under grad.
            now = tuple(r[:steps] for r in refs)
            scanned: tuple[jax.Array, tuple[jax.Array, jax.Array]] = jax.lax.scan(
                body, x0, (now, w)
            )
            x_last, (xs, us) = scanned
            u_last = control(x_last, tuple(r[steps] for r in refs))
            states = jnp.concatenate([xs, x_last[None]], axis=0)
            inputs = jnp.concatenate([us, u_last[None]], axis=0)
        t = (jnp.arange(steps + 1, dtype=states.dtype) * dt)[:, None]
        base = jnp.concatenate([states, inputs, t], axis=1)
        extra = [jnp.broadcast_to(f(base), (steps + 1,)) for f in signal_fns]
        table = jnp.concatenate([base, *(e[:, None] for e in extra)], axis=1) if extra else base
        return Rollout(states, inputs, table)

    return rollout


def _fleet_matrices_fn(
    mission: Mission, groups: tuple[Group, ...], chi_params: bool
) -> Callable[[dict[str, jax.Array], DTypeLike], GroupMatrices]:
    """(params, dtype) -> each group of linear agents' matrices; computed once, in one small
    compiled program, where no parameter is exogenous."""
    dt = mission.dt
    group_constant: GroupMatrices | None = None
    if not chi_params:
        fixed_params = {k: put(v) for k, v in mission.params.items()}
        group_constant = jax.jit(
            lambda p: group_matrices(groups, p, dt, jnp.float64))(fixed_params)

    def fleet_matrices(params: dict[str, jax.Array], dtype: DTypeLike) -> GroupMatrices:
        if group_constant is None:
            return group_matrices(groups, params, dt, jnp.dtype(dtype))
        return tuple(tuple(jnp.asarray(np.asarray(m), dtype) for m in mats)  # type: ignore[misc]
                     for mats in group_constant)

    return fleet_matrices


#: Steps per block of ``affine_states``.
AFFINE_BLOCK = 10


def affine_states(Phi: jax.Array, x0: jax.Array, drive: jax.Array) -> jax.Array:
    """x_0 .. x_T of x_{k+1} = Phi x_k + d_k for drive d (T, n): (T + 1, n).

    A ``lax.scan`` over blocks of AFFINE_BLOCK steps; inside a block every state is
    Phi^i x_start + sum_j Phi^(i-1-j) d_j, two small tensor contractions with the powers of
    Phi (computed once), so the sequential depth is T / AFFINE_BLOCK instead of T. Equal to
    the step-by-step recurrence up to rounding.
    """
    steps, n = drive.shape
    size = min(AFFINE_BLOCK, max(steps, 1))
    blocks = -(-steps // size)
    padded = jnp.concatenate([drive, jnp.zeros((blocks * size - steps, n), drive.dtype)])
    powers = [jnp.eye(n, dtype=Phi.dtype)]
    for _ in range(size):
        powers.append(Phi @ powers[-1])
    P = jnp.stack(powers)  # Phi^0 .. Phi^size
    lag = np.arange(1, size + 1)[:, None] - 1 - np.arange(size)[None, :]  # i - 1 - j
    G = jnp.where(jnp.asarray(lag >= 0)[..., None, None], P[np.maximum(lag, 0)], 0.0)

    def block(x: jax.Array, d: jax.Array) -> tuple[jax.Array, jax.Array]:
        xs = jnp.einsum("iab,b->ia", P[1:], x) + jnp.einsum("ijab,jb->ia", G, d)
        return xs[-1], xs

    _, xs = jax.lax.scan(block, x0, padded.reshape(blocks, size, n))
    return jnp.concatenate([x0[None], xs.reshape(blocks * size, n)[:steps]])


def effort(mission: Mission, rollout: Rollout) -> jax.Array:
    """Total impulse dt * sum_{k < T} ||u_k||_1 (N s for force inputs), feedback included."""
    return mission.dt * jnp.sum(jnp.abs(rollout.inputs[:-1]))


def formula_fn(
    mission: Mission,
    formula: ast.Formula | None = None,
    *,
    smoothing: float | None = None,
    at: str = "start",
) -> Callable[[jax.Array], jax.Array]:
    """The compiled robustness of ``formula`` (the spec by default) on the signal table."""
    return compile_formula(
        mission.spec if formula is None else formula,
        table_names(mission),
        mission.dt,
        smoothing=smoothing,
        at=at,
        text=mission.spec_text if formula is None else None,
        source=mission.source,
        batch=bool(mission.agents),
    )


def smooth_formula_fn(
    mission: Mission, formula: ast.Formula | None = None, *, at: str = "start"
) -> Callable[[jax.Array, jax.Array], jax.Array]:
    """The smooth robustness of ``formula`` (the spec by default) with k an argument:
    (table, k) -> rho, one compiled program for every k > 0."""
    return compile_smooth_formula(
        mission.spec if formula is None else formula,
        table_names(mission),
        mission.dt,
        at=at,
        text=mission.spec_text if formula is None else None,
        source=mission.source,
        batch=bool(mission.agents),
    )


def robustness_fn(
    mission: Mission, *, smoothing: float | None = None
) -> Callable[[Theta, jax.Array], jax.Array]:
    """(theta, chi) -> robustness of the spec at t = 0 (exact, or smooth with k)."""
    rollout = rollout_fn(mission)
    rho = formula_fn(mission, smoothing=smoothing)
    return lambda theta, chi: rho(rollout(theta, chi).table)


def initial_theta(mission: Mission, dtype: DTypeLike | None = None) -> Theta:
    """The mission's initial design as JAX arrays."""
    return {k: put(v, dtype) for k, v in design_space(mission).init.items()}


def simulate(
    mission: Mission, theta: Theta, chis: np.ndarray
) -> dict[str, np.ndarray]:
    """Simulate a batch of chi (shape (B, n_chi)) in one vmapped call.

    Returns NumPy arrays: ``states`` (B, T+1, n), ``inputs`` (B, T+1, m), ``table``
    (B, T+1, columns), ``robustness`` (B,) of the spec and ``formulas`` (B, n_formulas) of each
    named formula, all exact, plus ``effort`` (B,) and ``constraints`` (B, n_constraints), the
    exact margin of each hard constraint.
    """
    from .constraints import constraint_traces_fn, margins

    rollout = rollout_fn(mission)
    spec = formula_fn(mission)
    named = [formula_fn(mission, f) for f in mission.formulas.values()]
    traces = constraint_traces_fn(mission, table_names(mission))

    def one(chi: jax.Array) -> tuple[Rollout, jax.Array, jax.Array, jax.Array, jax.Array]:
        r = rollout(theta, chi)
        rhos = jnp.stack([f(r.table) for f in named]) if named else jnp.zeros((0,), chi.dtype)
        return r, spec(r.table), rhos, effort(mission, r), margins(traces(r.table))

    dtype = next(iter(theta.values())).dtype
    r, rho, rhos, eff, cons = jax.jit(jax.vmap(one))(jnp.asarray(chis, dtype))
    return {
        "states": np.asarray(r.states),
        "inputs": np.asarray(r.inputs),
        "table": np.asarray(r.table),
        "robustness": np.asarray(rho),
        "formulas": np.asarray(rhos),
        "effort": np.asarray(eff),
        "constraints": np.asarray(cons),
    }


__all__ = [
    "ExogenousSpace",
    "Rollout",
    "effort",
    "formula_fn",
    "initial_theta",
    "robustness_fn",
    "rollout_fn",
    "simulate",
    "smooth_formula_fn",
    "table_names",
]
