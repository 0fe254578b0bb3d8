"""Bounds on a plan's robustness over a box of chi: predicate tables, then the formula tree.

Two engines bound the base columns (states, inputs, t) over a box centre +- radius:

* ``affine``: when the closed loop is affine in chi, exact affine forms (see ``affine``);
  the per-plan data is the fitted ``AffineLoop``;
* ``interval``: otherwise, the step function interpreted on intervals (see ``stepbounds``);
  the per-plan data is theta.

Either gives bounds on every predicate's margin at every step, and ``intervals`` turns those
into bounds on the spec's robustness. ``BoxBounder`` is built once per mission; every method
is a pure JAX function of (engine data, centre, radius), so it jits and vmaps over boxes, and
one compiled program serves every plan of the mission.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TypeAlias

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from ..mission.model import Mission
from ..mission.simulate import actuator_bounds
from ..mission.spaces import Theta, exogenous_space
from ..problem import ExpressionBounder, Form, Pair, to_pair
from ..problem import inclusion as iv
from ..stl import ast
from ..stl.printer import format_formula
from . import _compiling as compiling
from ._affine import AffineFitter, AffineLoop, structurally_affine
from ._intervals import collect_predicates, formula_bounds
from ._stepbounds import interval_rollout_fn

AFFINE = "affine"
INTERVAL = "interval"

#: An engine's per-plan data: the fitted loop (AFFINE) or theta (INTERVAL).
EngineData: TypeAlias = AffineLoop | Theta
#: The interval engine's rollout: (theta, chi_lo, chi_hi) -> bounds on the base table.
IntervalRollout: TypeAlias = Callable[[Theta, jax.Array, jax.Array], Pair]
#: The compiled explanation of one engine: (data, centre, radius) -> ``_explain_box``'s triple.
ExplainFn: TypeAlias = Callable[
    [EngineData, jax.Array, jax.Array], tuple[jax.Array, jax.Array, jax.Array]
]


def margin_bounds(bounder: ExpressionBounder, pred: ast.Predicate) -> Pair:
    """(lo, hi) traces bounding a predicate's margin: e1 - e2 (>), e2 - e1 (<), -|e1 - e2| (==)."""
    left, right = bounder.form(pred.left), bounder.form(pred.right)
    if pred.rel in (">", ">=", "=="):
        margin = bounder.binary("-", left, right)
    else:
        margin = bounder.binary("-", right, left)
    if pred.rel == "==":
        return iv.neg(iv.absolute(to_pair(margin, bounder.n)))
    return to_pair(margin, bounder.n)


@dataclass(frozen=True)
class Limiting:
    """Where the lower bound of a box comes from: the active predicate and time step."""

    predicate: str  # the predicate's text
    time: float  # seconds
    step: int
    side: str  # "lower" (the predicate's lower bound limits) or "upper" (under a negation)
    formula: str | None  # the named formula with the lowest lower bound, if any
    formulas: dict[str, float]  # lower bound of every named formula on the box


class BoxBounder:
    """Sound bounds on the robustness of a mission's plans over boxes of chi."""

    def __init__(self, mission: Mission) -> None:
        self.mission = mission
        self.space = exogenous_space(mission)
        self.n = mission.steps + 1
        model = mission.model
        self.base_names = [*model.states, *model.inputs, "t"]
        self.predicates: list[ast.Predicate] = collect_predicates(
            [mission.spec, *mission.formulas.values()]
        )
        self._fitter = AffineFitter(mission) if structurally_affine(mission) else None
        # A saturated loop is affine wherever no input saturates: fit the loop without its
        # limits, and use it only if its inputs provably stay inside them over the whole box.
        self._limits = actuator_bounds(mission)
        unsaturated = None
        if self._limits is not None:
            unsaturated = replace(mission, design=replace(mission.design, actuator_limits={}))
        self._free_fitter = (AffineFitter(unsaturated) if unsaturated is not None
                             and structurally_affine(unsaturated) else None)
        self._rollout: IntervalRollout | None = None
        source = mission.source
        self.spec_bounds = formula_bounds(
            mission.spec, self.predicates, mission.dt, text=mission.spec_text, source=source
        )
        self.named_bounds = {
            name: formula_bounds(f, self.predicates, mission.dt, source=source)
            for name, f in mission.formulas.items()
        }
        self._explain: dict[str, ExplainFn] = {}

    def prepare(self, theta: Theta, *, seed: int = 0) -> tuple[str, EngineData]:
        """The engine for this plan and its data: (AFFINE, AffineLoop) or (INTERVAL, theta)."""
        if self._fitter is not None:
            loop = self._fitter(theta, seed=seed)
            if loop is not None:
                return AFFINE, loop
        if self._free_fitter is not None:
            loop = self._free_fitter(theta, seed=seed)
            if loop is not None and self._never_saturates(loop):
                return AFFINE, loop
        self._interval_rollout()
        return INTERVAL, theta

    def _interval_rollout(self) -> IntervalRollout:
        """The interval engine's rollout, built on first use."""
        if self._rollout is None:
            self._rollout = interval_rollout_fn(self.mission)
        return self._rollout

    def _never_saturates(self, loop: AffineLoop) -> bool:
        """Whether the unsaturated loop's inputs lie inside the actuator limits at every step
        for every chi in the whole box (then the saturated loop is this affine one)."""
        if self._limits is None:  # nothing to saturate
            return True
        space = self.space
        centre = jnp.asarray(0.5 * (space.lower + space.upper))
        radius = jnp.asarray(0.5 * (space.upper - space.lower)) * (1.0 + 1e-12)
        forms = loop.forms(centre, radius)
        n_state = len(self.mission.model.states)
        lo, hi = self._limits
        for j in range(len(self.mission.model.inputs)):
            u_lo, u_hi = to_pair(forms[n_state + j], self.n)
            if not (bool(jnp.all(u_lo >= lo[j])) and bool(jnp.all(u_hi <= hi[j]))):
                return False
        return True

    # ------------------------------------------------------------------ per box

    def expression_bounder(
        self, engine: str, data: EngineData, centre: jax.Array, radius: jax.Array
    ) -> ExpressionBounder:
        """Bounds on the base columns over the box, ready to bound any expression."""
        leaves: dict[str, Form]
        if engine == AFFINE and isinstance(data, AffineLoop):
            leaves = dict(zip(self.base_names, data.forms(centre, radius)))
        elif engine == INTERVAL and not isinstance(data, AffineLoop):
            lo, hi = self._interval_rollout()(data, centre - radius, centre + radius)
            leaves = {name: (lo[:, c], hi[:, c]) for c, name in enumerate(self.base_names)}
        else:
            raise ValueError(f"the {engine} engine cannot take {type(data).__name__} as data")
        return ExpressionBounder(leaves, self.mission.signals, self.n)

    def constraint_lowers(
        self, engine: str, data: EngineData, centre: jax.Array, radius: jax.Array
    ) -> jax.Array:
        """(n_constraints,) sound lower bounds on each hard constraint's margin over the box:
        min over its window of min(expr_lo - lo, hi - expr_hi) (NaN read as -inf)."""
        cons = list(self.mission.constraints.values())
        if not cons:
            return jnp.zeros((0,), centre.dtype)
        bounder = self.expression_bounder(engine, data, centre, radius)
        steps = np.arange(self.n)
        out = []
        for c in cons:
            value = to_pair(bounder.form(c.expr), self.n)
            sides = []
            if c.lo is not None:
                sides.append(iv.sub(value, (jnp.full(self.n, c.lo), jnp.full(self.n, c.lo)))[0])
            if c.hi is not None:
                sides.append(iv.sub((jnp.full(self.n, c.hi), jnp.full(self.n, c.hi)), value)[0])
            margin = sides[0] if len(sides) == 1 else jnp.minimum(*sides)
            margin = jnp.where(jnp.isnan(margin), -jnp.inf, margin)
            window = jnp.asarray((steps >= c.first) & (steps <= c.last))
            out.append(jnp.min(jnp.where(window, margin, jnp.inf)))
        return jnp.stack(out)

    def target_lower(
        self,
        engine: str,
        data: EngineData,
        centre: jax.Array,
        radius: jax.Array,
        target: jax.Array | int,
    ) -> jax.Array:
        """A lower bound over the box of target 0 (the spec's robustness) or target j >= 1
        (constraint j - 1's margin); ``target`` may be traced."""
        if not self.mission.constraints:
            return self.lower(engine, data, centre, radius)
        values = jnp.concatenate([
            self.lower(engine, data, centre, radius)[None],
            self.constraint_lowers(engine, data, centre, radius),
        ])
        return values[target]

    def predicate_tables(
        self, engine: str, data: EngineData, centre: jax.Array, radius: jax.Array
    ) -> Pair:
        """(P_lo, P_hi), each (n_predicates, N): bounds on every predicate margin."""
        bounder = self.expression_bounder(engine, data, centre, radius)
        rows_lo, rows_hi = [], []
        for pred in self.predicates:
            lo, hi = margin_bounds(bounder, pred)
            rows_lo.append(lo)
            rows_hi.append(hi)
        if not rows_lo:
            empty = jnp.zeros((0, self.n), centre.dtype)
            return empty, empty
        return jnp.stack(rows_lo), jnp.stack(rows_hi)

    def lower(
        self, engine: str, data: EngineData, centre: jax.Array, radius: jax.Array
    ) -> jax.Array:
        """A lower bound on the spec's robustness at t = 0 over the box (NaN read as -inf)."""
        P_lo, P_hi = self.predicate_tables(engine, data, centre, radius)
        value = self.spec_bounds(P_lo, P_hi)[0][0]
        return jnp.where(jnp.isnan(value), -jnp.inf, value)

    def bounds(
        self, engine: str, data: EngineData, centre: jax.Array, radius: jax.Array
    ) -> Pair:
        """(lower, upper) bounds on the spec's robustness at t = 0 over the box."""
        P_lo, P_hi = self.predicate_tables(engine, data, centre, radius)
        lo, hi = self.spec_bounds(P_lo, P_hi)
        return (
            jnp.where(jnp.isnan(lo[0]), -jnp.inf, lo[0]),
            jnp.where(jnp.isnan(hi[0]), jnp.inf, hi[0]),
        )

    def lower_and_split_scores(
        self, engine: str, data: EngineData, centre: jax.Array, radius: jax.Array,
        target: jax.Array | int = 0,
    ) -> Pair:
        """The lower bound of the target (see ``target_lower``) and, per dimension,
        |dL/d radius_j| * radius_j: how much shrinking that side of the box would raise the
        bound, to first order.

        The interval engine returns zero scores (the search then splits the widest side):
        differentiating an interval rollout costs far more to compile than it saves.
        """
        if engine != AFFINE:
            return self.target_lower(engine, data, centre, radius, target), jnp.zeros_like(
                radius)
        value, grad = jax.value_and_grad(
            lambda r: self.target_lower(engine, data, centre, r, target)
        )(radius)
        score = jnp.where(jnp.isfinite(grad), jnp.abs(grad) * radius, 0.0)
        return value, score

    def _explain_box(
        self, engine: str, data: EngineData, centre: jax.Array, radius: jax.Array
    ) -> tuple[jax.Array, jax.Array, jax.Array]:
        """d(lower bound)/d(predicate bound tables), and every named formula's lower bound."""
        P_lo, P_hi = self.predicate_tables(engine, data, centre, radius)

        def spec_lower(a: jax.Array, b: jax.Array) -> jax.Array:
            return self.spec_bounds(a, b)[0][0]

        g_lo, g_hi = jax.grad(spec_lower, argnums=(0, 1))(P_lo, P_hi)
        named = [fb(P_lo, P_hi)[0][0] for fb in self.named_bounds.values()]
        return g_lo, g_hi, jnp.stack(named) if named else jnp.zeros((0,), P_lo.dtype)

    def limiting(
        self, engine: str, data: EngineData, lo: np.ndarray, hi: np.ndarray
    ) -> Limiting:
        """Which predicate, at which step, sets the lower bound on this box."""
        if engine not in self._explain:
            self._explain[engine] = compiling.jit(
                lambda d, c, r: self._explain_box(engine, d, c, r)
            )
        g_lo, g_hi, named = self._explain[engine](data, *box_centre_radius(lo, hi))
        g_lo, g_hi = np.abs(np.nan_to_num(np.asarray(g_lo))), np.abs(np.nan_to_num(g_hi))
        formulas = {name: float(v) for name, v in zip(self.named_bounds, np.asarray(named))}
        worst = min(formulas, key=formulas.__getitem__) if formulas else None
        if not self.predicates or max(g_lo.max(), g_hi.max()) <= 0:
            return Limiting("", 0.0, 0, "lower", worst, formulas)
        side = "lower" if g_lo.max() >= g_hi.max() else "upper"
        table = g_lo if side == "lower" else g_hi
        row, step = np.unravel_index(int(np.argmax(table)), table.shape)
        return Limiting(
            predicate=format_formula(self.predicates[row]),
            time=float(step * self.mission.dt),
            step=int(step),
            side=side,
            formula=worst,
            formulas=formulas,
        )


def box_centre_radius(lo: ArrayLike, hi: ArrayLike) -> tuple[jax.Array, jax.Array]:
    """Centre and a radius that covers [lo, hi] despite rounding of the centre."""
    lo_, hi_ = jnp.asarray(lo), jnp.asarray(hi)
    centre = 0.5 * (lo_ + hi_)
    radius = jnp.maximum(hi_ - centre, centre - lo_) * (1.0 + 1e-12)
    return centre, radius
