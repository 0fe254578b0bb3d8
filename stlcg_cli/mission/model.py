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
    #: Actuator limits of a tracking design: input -> (lo, hi). The applied input is
    #: clip(u_ref - K (x - x_ref), lo, hi), inside the closed loop (see ``simulate``).
    actuator_limits: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    #: A tracking design's box entry by entry, where it is not ``bounds`` everywhere: array
    #: name -> (lower, upper), K's of shape m x n, u_ref's (m,) and x_ref's (n,) per column.
    #: A fleet's K is block-diagonal: each agent's gain block has the agent's bounds and
    #: every other entry is pinned to 0 (lower = upper = 0), so each agent feeds back its own
    #: state only.
    entry_bounds: Mapping[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)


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
    """J = -rho + effort_weight * dt * sum_k ||u_k||_1 (the paper's total impulse)
    + dt * sum_{k < T} [sum_i q_i (x_i,k - r_i)^2 + sum_j s_j u_j,k^2]
    + sum_i p_i (x_i,T - r_i)^2,

    with q = ``state_weights``, r = ``state_targets`` (0 where not given), s =
    ``input_weights`` and p = ``terminal_weights``, all by component name.
    """

    effort_weight: float = 0.0
    state_weights: Mapping[str, float] = field(default_factory=dict)
    state_targets: Mapping[str, float] = field(default_factory=dict)
    input_weights: Mapping[str, float] = field(default_factory=dict)
    terminal_weights: Mapping[str, float] = field(default_factory=dict)

    @property
    def quadratic(self) -> bool:
        """Whether any quadratic term has a weight."""
        return bool(self.state_weights or self.input_weights or self.terminal_weights)


@dataclass(frozen=True)
class Constraint:
    """A hard constraint lo <= expr <= hi at every step k with t_k in the window.

    ``lo`` or ``hi`` may be None (one-sided). ``first`` and ``last`` are the window's steps
    (inclusive, clamped to the horizon). ``line`` / ``column`` locate the constraint in the
    mission file for later errors.
    """

    name: str
    expr: ast.Expr
    text: str
    lo: float | None
    hi: float | None
    first: int
    last: int
    window: tuple[float, float] | None = None  # seconds, as written; None = every step
    line: int | None = None
    column: int | None = None


@dataclass(frozen=True)
class Agent:
    """One agent of a fleet mission: its name, its own model and parameter values, and its
    quantities as the fleet's product model names them (``r1.px``).

    ``local_names`` are the agent's own quantities (its model's states and inputs, then its
    signals), unqualified; ``position`` the ones ``dist`` measures between (and plots draw).
    """

    name: str
    model: Model
    params: Mapping[str, float]
    local_names: tuple[str, ...]
    position: tuple[str, ...]
    states: tuple[str, ...]
    inputs: tuple[str, ...]

    @property
    def kind(self) -> str:
        """The agent's model id (for messages)."""
        return self.model.id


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
    constraints: Mapping[str, Constraint] = field(default_factory=dict)
    planner: Mapping[str, object] = field(default_factory=dict)
    description: str = ""
    source: str | None = None
    text: str = ""
    signal_texts: Mapping[str, str] = field(default_factory=dict)
    formula_texts: Mapping[str, str] = field(default_factory=dict)
    spec_text: str = ""
    #: Named regions (``stl.regions`` objects) and groups (nested tuples of region names).
    regions: Mapping[str, object] = field(default_factory=dict)
    groups: Mapping[str, tuple[object, ...]] = field(default_factory=dict)
    #: A fleet mission's agents by name, in file order (empty for a mission of one agent);
    #: ``model`` is then their product (``dynamics.product``).
    agents: Mapping[str, Agent] = field(default_factory=dict)

    @property
    def steps(self) -> int:
        """T, the number of steps; the trace has T + 1 samples t = 0, dt, ..., horizon."""
        return round(self.horizon / self.dt)
