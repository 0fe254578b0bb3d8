"""Proven upper bounds on the robustness any design can reach, and what blocks a plan.

A planner that fails says little: the search may have been too weak, or no plan may exist.
Two sound bounds tell the cases apart:

* ``interval_bound``, before any work: the spec evaluated on intervals, which hold every
  design's trace. At t = 0 the state is the start, which no design changes; later samples
  lie within the hard constraints' bounds on single states (an arena) and the design's input
  box. A start inside an obstacle gives a negative bound at once. Evaluated over the whole
  start box, at the nominal start and at the box's corners: since a robust plan must hold at
  every start of the box, any one of them with a negative bound proves that none exists.
* ``mip.milp_bound``, for linear dynamics and open-loop designs: HiGHS's dual bound of a
  relaxed nominal MILP (see there).
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..mission.model import Mission
from ..mission.spaces import exogenous_space
from ..stl import ast
from ..stl.interval_eval import Bound, IntervalEvaluator
from ..stl.printer import format_formula

#: A bound below -TOLERANCE proves that no plan exists (HiGHS's tolerances are about 1e-6).
TOLERANCE = 1e-6
#: Corners of the start box checked by the interval bound at most (2^6).
CORNER_DIMS = 6


@dataclass(frozen=True)
class UpperBound:
    """No design's robustness exceeds ``value`` at ``where`` (so none at every chi of the box).

    ``method``: "interval" (the spec on intervals of every design's trace), "milp" (HiGHS's
    dual bound of the nominal MILP) or "none" (nothing proven: value = inf). ``blocking``
    names what cannot hold, when the value is negative.
    """

    value: float
    method: str
    where: str
    detail: str
    seconds: float
    blocking: str = ""
    #: the exogenous initial states of the start it was proven at (None: every start of the
    #: box at once, or the nominal chi of a mission without uncertain initial states)
    start: tuple[float, ...] | None = None

    @property
    def proves_infeasible(self) -> bool:
        """Whether the bound proves that no robust plan exists."""
        return self.value < -TOLERANCE

    def as_dict(self) -> dict[str, Any]:
        from ..io import finite_or_none

        return {"value": finite_or_none(self.value), "method": self.method,
                "where": self.where, "detail": self.detail, "seconds": self.seconds,
                "blocking": self.blocking or None, "infeasible": self.proves_infeasible,
                "start": None if self.start is None else list(self.start)}


NOTHING = UpperBound(math.inf, "none", "", "nothing proven", 0.0)


def tighter(a: UpperBound, b: UpperBound | None) -> UpperBound:
    """The lower of two bounds (both hold)."""
    if b is None or a.value <= b.value:
        return a
    return b


# ---------------------------------------------------------------------------- intervals
def interval_bound(mission: Mission) -> UpperBound:
    """The spec on intervals of every design's trace (see the module docstring)."""
    start = time.perf_counter()
    space = exogenous_space(mission)
    n_x0 = len(space.state_index)
    candidates: list[tuple[str, np.ndarray, np.ndarray, bool]] = []
    if n_x0:
        lo, hi = space.lower[:n_x0], space.upper[:n_x0]
        candidates.append(("every start in the box", lo, hi, False))
    nominal = space.nominal[:n_x0]
    candidates.append((f"the nominal start {_point(mission, nominal)}", nominal, nominal,
                       n_x0 > 0))
    if 0 < n_x0 <= CORNER_DIMS:
        for corner in itertools.product(*zip(space.lower[:n_x0], space.upper[:n_x0])):
            point = np.asarray(corner, float)
            if not np.array_equal(point, nominal):
                candidates.append((f"the start {_point(mission, point)}", point, point, True))
    best = NOTHING
    detail = ("the spec on intervals holding every design's trace (the start exact, then the "
              "hard constraints' bounds on single states and the input box)")
    for where, lo, hi, is_point in candidates:
        evaluator = _evaluator(mission, space.state_index, lo, hi)
        value = float(evaluator.formula(mission.spec)[1][0])
        if value < best.value:
            at = tuple(float(v) for v in lo) if is_point else None
            blocking = (_explain(mission, evaluator, where) if value < -TOLERANCE else "")
            best = UpperBound(value, "interval", where, detail, 0.0, blocking, at)
            if best.proves_infeasible:
                break
    return replace(best, seconds=time.perf_counter() - start)


def _point(mission: Mission, x0: np.ndarray) -> str:
    names = list(mission.exogenous.initial_state)
    return "(" + ", ".join(f"{n} = {v:g}" for n, v in zip(names, x0)) + ")"


def _evaluator(mission: Mission, state_index: Sequence[int], lo0: np.ndarray,
               hi0: np.ndarray) -> IntervalEvaluator:
    """Intervals holding every design's trace, with the exogenous initial states in
    [lo0, hi0]."""
    model = mission.model
    n = mission.steps + 1
    leaves: dict[str, Bound] = {}
    x0 = np.asarray([mission.initial_state[s] for s in model.states], float)
    x0_lo, x0_hi = x0.copy(), x0.copy()
    x0_lo[list(state_index)] = lo0
    x0_hi[list(state_index)] = hi0
    single = _single_state_bounds(mission)
    for i, name in enumerate(model.states):
        lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
        for first, last, a, b in single.get(name, ()):
            lo[first:last + 1] = np.maximum(lo[first:last + 1], a)
            hi[first:last + 1] = np.minimum(hi[first:last + 1], b)
        lo[0], hi[0] = x0_lo[i], x0_hi[i]
        leaves[name] = (lo, hi)
    bounds = mission.design.input_bounds if mission.design.kind == "open-loop" else {}
    for name in model.inputs:
        a, b = bounds.get(name, (-math.inf, math.inf))
        leaves[name] = (np.full(n, float(a)), np.full(n, float(b)))
    t = np.arange(n, dtype=np.float64) * mission.dt
    leaves["t"] = (t, t)
    return IntervalEvaluator(leaves, mission.signals, n, mission.dt, text=mission.spec_text)


def _single_state_bounds(mission: Mission) -> dict[str, list[tuple[int, int, float, float]]]:
    """Hard constraints on one state alone (an arena): state -> (first, last, lo, hi)."""
    out: dict[str, list[tuple[int, int, float, float]]] = {}
    for c in mission.constraints.values():
        if isinstance(c.expr, ast.Name) and c.expr.name in mission.model.states:
            lo = -math.inf if c.lo is None else float(c.lo)
            hi = math.inf if c.hi is None else float(c.hi)
            out.setdefault(c.expr.name, []).append((c.first, c.last, lo, hi))
    return out


def _explain(mission: Mission, evaluator: IntervalEvaluator, where: str) -> str:
    """What cannot hold, from the spec down to a predicate at a step."""
    names = {f: n for n, f in mission.formulas.items()}
    regions = _region_tests(mission)
    node, step = mission.spec, 0
    named: str | None = names.get(node)

    def upper(f: ast.Formula) -> np.ndarray:
        return evaluator.formula(f)[1]

    for _ in range(64):  # the descent ends at a predicate or an operator it cannot split
        nxt: tuple[ast.Formula, int] | None = None
        if isinstance(node, ast.And):
            nxt = next(((op, step) for op in node.operands if upper(op)[step] < -TOLERANCE),
                       None)
        elif isinstance(node, ast.Always):
            span = evaluator.steps(node.interval)
            last = mission.steps if span.hi is None else min(step + span.hi, mission.steps)
            inner = upper(node.operand)
            nxt = next(((node.operand, s) for s in range(min(step + span.lo, mission.steps),
                                                         last + 1)
                        if inner[s] < -TOLERANCE), None)
        if nxt is None:
            break
        node, step = nxt
        named = names.get(node, named)
    what = regions.get(node) if isinstance(node, ast.Predicate) else None
    time_s = f"t = {step * mission.dt:g} s"
    if what is not None:
        kind, region = what
        fact = (f"{where} lies {'outside' if kind == 'inside' else 'inside'} '{region}' at "
                f"{time_s}")
    else:
        fact = (f"at {time_s}, '{_text(mission, node)}' cannot hold from {where} (its "
                f"robustness is at most {float(upper(node)[step]):.4g})")
    if named is not None:
        return f"{fact}, so '{named}' cannot hold"
    return fact


def _region_tests(mission: Mission) -> dict[ast.Formula, tuple[str, str]]:
    """Predicates that test a region: -> ("inside" | "outside", region name)."""
    out: dict[ast.Formula, tuple[str, str]] = {}
    for name, region in mission.regions.items():
        distance = getattr(region, "signed_distance", None)
        if distance is None:
            continue
        expr = distance()
        out[ast.Predicate(expr, ">=", ast.Number(0.0))] = ("inside", name)
        out[ast.Predicate(expr, "<=", ast.Number(0.0))] = ("outside", name)
    return out


def _text(mission: Mission, node: ast.Formula) -> str:
    span = getattr(node, "span", None)
    if span is not None and mission.spec_text and 0 <= span.start < span.end <= len(
            mission.spec_text):
        return mission.spec_text[span.start:span.end]
    return format_formula(node)


def summary(bound: UpperBound) -> str:
    """One line for the plan's notes."""
    if bound.method == "none":
        return "upper bound: nothing proven"
    text = (f"upper bound on the robustness any design reaches at {bound.where}: "
            f"{bound.value:.6g} ({bound.method})")
    if bound.blocking:
        text += f"; {bound.blocking}"
    return text
