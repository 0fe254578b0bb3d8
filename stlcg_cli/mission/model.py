"""The validated, immutable form of a mission file."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from ..dynamics.base import Model
from ..stl import ast


@dataclass(frozen=True)
class Box:
    """A closed interval [lo, hi] with a nominal value inside it (the centre by default)."""

    lo: float
    hi: float
    nominal: float


@dataclass(frozen=True)
class Design:
    """What the planner may choose (theta).

    ``kind="tracking"``: u_k = u_ref(k) - K (x_k - x_ref(k)); theta = {K, u_ref, x_ref}, every
    entry boxed to ``bounds``. ``kind="open-loop"``: u_k = u(k); theta = {u}, each input boxed by
    ``input_bounds``. References / inputs live at knots every ``knot_every`` steps, held or
    linearly interpolated between knots (``interpolation``). ``init`` holds initial values of
    theta's arrays (missing ones start at zero, or at the box centre for open-loop inputs).
    """

    kind: str
    bounds: tuple[float, float] | None = None
    input_bounds: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    knot_every: int = 1
    interpolation: str = "hold"
    init: Mapping[str, np.ndarray] = field(default_factory=dict)


def knot_count(steps: int, knot_every: int, interpolation: str) -> int:
    """Number of knots for T steps: ceil(T / e) held knots, or one more when interpolating."""
    held = -(-steps // knot_every)
    return held + 1 if interpolation == "linear" else held


@dataclass(frozen=True)
class Exogenous:
    """What the world may choose (chi), each component a Box.

    ``initial_state``: components of x_0 (by state name); ``params``: model parameters (by
    name); ``disturbance``: an additive disturbance per step (by the model's disturbance
    names), the same box at every step, T x n_w numbers in all.
    """

    initial_state: Mapping[str, Box] = field(default_factory=dict)
    params: Mapping[str, Box] = field(default_factory=dict)
    disturbance: Mapping[str, Box] = field(default_factory=dict)


@dataclass(frozen=True)
class Cost:
    """J = -rho + effort_weight * dt * sum_k ||u_k||_1 (the paper's total impulse)."""

    effort_weight: float = 0.0


@dataclass(frozen=True)
class Mission:
    """A whole planning problem, validated: every name resolved, every box well formed."""

    name: str
    model: Model
    params: Mapping[str, float]
    horizon: float
    dt: float
    initial_state: Mapping[str, float]
    signals: Mapping[str, ast.Expr]
    formulas: Mapping[str, ast.Formula]
    spec: ast.Formula
    design: Design
    exogenous: Exogenous
    cost: Cost = Cost()
    planner: Mapping[str, object] = field(default_factory=dict)
    description: str = ""
    source: str | None = None
    text: str = ""
    signal_texts: Mapping[str, str] = field(default_factory=dict)
    formula_texts: Mapping[str, str] = field(default_factory=dict)
    spec_text: str = ""
    #: Named regions (``stl.regions`` objects) and groups (nested tuples of region names).
    regions: Mapping[str, object] = field(default_factory=dict)
    groups: Mapping[str, tuple] = field(default_factory=dict)

    @property
    def steps(self) -> int:
        """T, the number of steps; the trace has T + 1 samples t = 0, dt, ..., horizon."""
        return round(self.horizon / self.dt)
