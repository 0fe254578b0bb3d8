"""Encoded robustness values over a MILP, and the rows for their min, max and norms.

A value is a constant (possibly +-inf) or the min of affine expressions with sound bounds
(``Bounded``). A min needs no binaries (v <= each operand); a max of n operands needs n
binaries (one when n = 2) and big-M rows ``v <= a_i + M_i (1 - b_i)``, every M_i computed from
interval bounds of the operands rather than one global constant. Mins and maxes also carry
the bound of their operands' pairwise mean, min(a, b) <= (a + b) / 2 <= max(a, b), which keeps
the big-M constants of a box's face margins at its half-width. Norms are polygons with
``facets`` sides per plane (nested for 3 or more arguments): ``norm_upper`` over-estimates
(linear rows), ``norm_lower`` under-estimates (binaries choose a facet), each level by at most
a factor cos(pi / facets). ``mip_predicates`` and ``mip_encode`` build on these.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import SpecError
from ._milp import LinExpr, Milp

INF = math.inf


@dataclass(frozen=True)
class Bounded:
    """An affine expression with sound bounds [lo, hi] over the MILP's variable box."""

    expr: LinExpr
    lo: float
    hi: float


#: An encoded robustness value: a constant (possibly +-inf) or the min of bounded expressions.
Value = float | tuple[Bounded, ...]

#: Min-sets longer than this become one variable (keeps rows linear in the formula size).
_FLAT_LIMIT = 8

#: The entry of an encoded trace at a step nobody asked for (``StlEncoder.encode``'s
#: ``steps``): no variable or row was made for it, and combining it is an internal error.
UNUSED: float = float("nan")


def value_bounds(v: Value) -> tuple[float, float]:
    """Sound [lo, hi] of an encoded value."""
    if isinstance(v, float):
        return v, v
    return min(b.lo for b in v), min(b.hi for b in v)


def value_at(v: Value, x: np.ndarray) -> float:
    """An encoded value at a MILP solution."""
    if isinstance(v, float):
        return v
    return min(b.expr.value(x) for b in v)


class ValueEncoder:
    """Adds the rows for min, max and norms of encoded values to one MILP."""

    def __init__(self, milp: Milp, *, facets: int = 16, relax: bool = False) -> None:
        """``relax``: polygons that err the other way (inscribed where a norm is bounded from
        above, circumscribed from below), so that every encoded value may reach or exceed
        the exact one and the MILP's optimum bounds the exact optimum from above."""
        if facets < 4:
            raise SpecError(f"the norm polygons need at least 4 facets, got {facets}")
        self.milp = milp
        self.facets = int(facets)
        self.relax = bool(relax)

    # ------------------------------------------------------------------ bounds
    def bounds(self, expr: LinExpr) -> tuple[float, float]:
        """Interval of an affine expression over the variable box (padded outward)."""
        lo = hi = expr.const
        for j, c in expr.coefs.items():
            a, b = self.milp.lower[j], self.milp.upper[j]
            if c >= 0:
                lo += c * a
                hi += c * b
            else:
                lo += c * b
                hi += c * a
        pad = 1e-9 * (1.0 + abs(lo) + abs(hi))
        return lo - pad, hi + pad

    def bounded(self, expr: LinExpr) -> Bounded:
        """The expression with its interval over the variable box."""
        lo, hi = self.bounds(expr)
        return Bounded(expr, lo, hi)

    # ------------------------------------------------------------------ min / max
    def pair_mean(self, items: Sequence[Bounded], *, upper: bool) -> Bounded | None:
        """The mean of the two items whose mean has the lowest upper bound (``upper``) or
        the highest lower bound, if that bound is tighter than every item's own: min(a, b)
        <= (a + b) / 2 <= max(a, b). Opposite faces of a box cancel in the sum, so the min of
        a box's face margins is bounded by half its width, not by the arena."""
        if not 2 <= len(items) <= _FLAT_LIMIT:
            return None
        best = min(b.hi for b in items) if upper else max(b.lo for b in items)
        out = None
        for i in range(len(items)):
            for j in range(i + 1, len(items)):
                mean = self.bounded((items[i].expr + items[j].expr) * 0.5)
                bound = mean.hi if upper else mean.lo
                tol = 1e-9 * (1.0 + abs(best))
                if (bound < best - tol) if upper else (bound > best + tol):
                    best, out = bound, mean
        return out

    def vmin(self, values: Sequence[Value]) -> Value:
        """The min of encoded values: no binaries."""
        items: list[Bounded] = []
        for v in values:
            check_used(v)
            if isinstance(v, float):
                if v == -INF:
                    return -INF
                if v == INF:
                    continue
                items.append(Bounded(LinExpr(const=v), v, v))
            else:
                items.extend(v)
        if not items:
            return INF
        if all(b.expr.is_constant for b in items):
            return float(min(b.expr.const for b in items))
        items = _dedupe(items)
        pair = self.pair_mean(items, upper=True)
        if pair is not None:  # min(a, b) <= (a + b) / 2: a tighter hi, and still exact
            items.append(pair)
        if len(items) <= _FLAT_LIMIT:
            return tuple(items)
        lo, hi = min(b.lo for b in items), min(b.hi for b in items)
        z = self.milp.var(lo, hi)
        for b in items:
            self.milp.at_most(LinExpr.var(z) - b.expr)
        return (Bounded(LinExpr.var(z), lo, hi),)

    def vmax(self, values: Sequence[Value]) -> Value:
        """The max of encoded values: binaries and big-M rows (see the module docstring)."""
        kept: list[Value] = []
        for v in values:
            check_used(v)
            if isinstance(v, float):
                if v == INF:
                    return INF
                if v == -INF:
                    continue
            kept.append(v)
        if not kept:
            return -INF
        constants = [v for v in kept if isinstance(v, float)]
        if len(constants) == len(kept):
            return float(max(constants))
        bounds = [value_bounds(v) for v in kept]
        best_lo = max(lo for lo, _ in bounds)
        # an operand that can never exceed another's lower bound is never the max
        live = [v for v, (_, hi) in zip(kept, bounds) if hi >= best_lo]
        if len(live) == 1:
            return live[0]
        live_bounds = [value_bounds(v) for v in live]
        lo = max(b[0] for b in live_bounds)
        hi = max(b[1] for b in live_bounds)
        y = self.milp.var(lo, hi)
        yexpr = LinExpr.var(y)
        if len(live) == 2:
            b0 = self.milp.binary()
            selectors = [LinExpr.var(b0), 1.0 - LinExpr.var(b0)]
        else:
            ids = [self.milp.binary() for _ in live]
            selectors = [LinExpr.var(j) for j in ids]
            self.milp.equal(sum(selectors, LinExpr()), 1.0)
        for v, sel in zip(live, selectors):
            items = (Bounded(LinExpr(const=v), v, v),) if isinstance(v, float) else v
            for b in items:
                big_m = max(hi - b.lo, 0.0)
                # y <= a + M (1 - sel)
                self.milp.at_most(yexpr - b.expr + big_m * sel, big_m)
        return (Bounded(yexpr, lo, hi),)

    # ------------------------------------------------------------------ max and norm atoms
    def max_lower(self, args: list[Bounded]) -> Bounded:
        """A value at or below max(args), equal to it for some choice of the binaries."""
        v = self.vmax([(b,) for b in args])
        if isinstance(v, float):
            return Bounded(LinExpr(const=v), v, v)
        return v[0] if len(v) == 1 else self.as_var(v)

    def max_upper(self, args: list[Bounded]) -> Bounded:
        """A variable at or above max(args): linear rows, no binaries."""
        pair = self.pair_mean(args, upper=False)  # max(a, b) >= (a + b) / 2
        lo = max(b.lo for b in args) if pair is None else pair.lo
        hi = max(b.hi for b in args)
        s = self.milp.var(lo, hi)
        for b in args:
            self.milp.at_most(b.expr - LinExpr.var(s))
        return Bounded(LinExpr.var(s), lo, hi)

    def as_var(self, items: tuple[Bounded, ...]) -> Bounded:
        """One variable at or below the min of ``items`` (a row z <= b for each)."""
        lo, hi = min(b.lo for b in items), min(b.hi for b in items)
        z = self.milp.var(lo, hi)
        for b in items:
            self.milp.at_most(LinExpr.var(z) - b.expr)
        return Bounded(LinExpr.var(z), lo, hi)

    def norm_upper(self, args: list[Bounded]) -> Bounded:
        """s >= ||args||: linear rows, nested polygons (over-estimates by <= 1/cos(pi/f))."""
        if len(args) == 1:
            (a,) = args
            hi = max(abs(a.lo), abs(a.hi))
            s = self.milp.var(0.0, hi)
            self.milp.at_most(a.expr - LinExpr.var(s))
            self.milp.at_most(-a.expr - LinExpr.var(s))
            return Bounded(LinExpr.var(s), 0.0, hi)
        current = self._polygon_upper(args[0], args[1], full=True)
        for a in args[2:]:
            current = self._polygon_upper(current, a, full=False)
        return current

    def _polygon_upper(self, a: Bounded, b: Bounded, *, full: bool) -> Bounded:
        directions, cos_half = _directions(self.facets, full)
        if self.relax:  # s >= the inscribed polygon's gauge, which is <= the norm
            cos_half = 1.0
        hi = math.hypot(max(abs(a.lo), abs(a.hi)), max(abs(b.lo), abs(b.hi))) / cos_half
        s = self.milp.var(0.0, hi * (1 + 1e-9) + 1e-12)
        for c, d in directions:
            # cos(pi/f) * s >= c a + d b
            self.milp.at_most(a.expr * c + b.expr * d - LinExpr.var(s) * cos_half)
        return Bounded(LinExpr.var(s), 0.0, hi)

    def norm_lower(self, args: list[Bounded]) -> Bounded:
        """l <= ||args||: binaries choose one polygon facet (under-estimates by cos(pi/f))."""
        current = self._polygon_lower([args[0]], full=True) if len(args) == 1 else None
        if current is None:
            current = self._polygon_lower([args[0], args[1]], full=True)
            for a in args[2:]:
                current = self._polygon_lower([current, a], full=False)
        return current

    def _polygon_lower(self, args: list[Bounded], *, full: bool) -> Bounded:
        one = [(1.0,), (-1.0,)]
        directions, cos_half = (one, 1.0) if len(args) == 1 else _directions(self.facets, full)
        hi = math.sqrt(sum(max(abs(b.lo), abs(b.hi)) ** 2 for b in args))
        # relaxed: l <= the circumscribed polygon's gauge, which is >= the norm
        scale = 1.0 / cos_half if self.relax else 1.0
        hi *= scale
        rows = [sum((b.expr * (w * scale) for b, w in zip(args, dvec)), LinExpr())
                for dvec in directions]
        candidates = [self.bounded(r) for r in rows]
        # a facet that is never positive is never needed: l = 0 is always allowed
        live = [c for c in candidates if c.hi > 0]
        if not live:
            return Bounded(LinExpr(), 0.0, 0.0)
        v = self.vmax([(c,) for c in live])
        if isinstance(v, float):
            return Bounded(LinExpr(const=max(v, 0.0)), max(v, 0.0), max(v, 0.0))
        b = v[0] if len(v) == 1 else self.as_var(v)
        # l = max(chosen facet, 0) would be tighter only by the zero clip; keep l <= facet
        return Bounded(b.expr, b.lo, min(b.hi, hi * (1 + 1e-9) + 1e-12))


def _directions(facets: int, full: bool) -> tuple[list[tuple[float, float]], float]:
    """Unit vectors every 2 pi / f around the circle (or about as often over the right
    half-circle), and cos of the largest angle between any unit vector of that arc and the
    nearest of them: max_j d_j . a >= cos * ||a|| there."""
    if full:
        angles = [2 * math.pi * j / facets for j in range(facets)]
        cos_half = math.cos(math.pi / facets)
    else:
        half = max(facets // 2, 2)
        angles = [-math.pi / 2 + math.pi * j / half for j in range(half + 1)]
        cos_half = math.cos(math.pi / (2 * half))
    return [(math.cos(a), math.sin(a)) for a in angles], cos_half


def check_used(v: Value) -> None:
    """RuntimeError if an entry that was never encoded (``UNUSED``) is combined: the demand
    pass and the encoding disagree."""
    if v is UNUSED:
        raise RuntimeError("internal error: an unencoded step's value was used")


def _dedupe(items: list[Bounded]) -> list[Bounded]:
    seen: set[tuple[tuple[tuple[int, float], ...], float]] = set()
    out = []
    for b in items:
        key = (tuple(sorted(b.expr.coefs.items())), b.expr.const)
        if key not in seen:
            seen.add(key)
            out.append(b)
    return out
