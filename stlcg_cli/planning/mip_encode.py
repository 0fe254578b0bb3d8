"""Encode the exact STL robustness of a trace of MILP variables as mixed-integer constraints.

The encoding is the robustness *lower bound* of Sadraddini and Belta (2015): every encoded
value v of a sub-formula satisfies v <= rho (so a plan the MILP accepts with value r really has
robustness >= r), and for every plan some choice of the binaries makes v = rho, so maximising
gives the exact optimum. Negations are pushed to the predicates (``sign``). A min needs no
binaries (v <= each operand); a max of n operands needs n binaries (one when n = 2) and big-M
rows ``v <= a_i + M_i (1 - b_i)``, every M_i computed from interval bounds of the operands
rather than one global constant. Unbounded windows and until use the O(N) recursions
F(t) = max(phi(t), F(t + 1)) and U(t) = min(phi(t), max(psi(t), U(t + 1))); bounded windows
enumerate theirs, O(N w). Asked for some steps only (``encode(..., steps=...)``, a spec at
t = 0), the encoder builds only what those steps read, and an unbounded window read at few
steps becomes one max over its whole window there (binaries that sum to 1). Mins and maxes
also carry the bound of their operands' pairwise mean, min(a, b) <= (a + b) / 2 <= max(a, b),
which keeps the big-M constants of a box's face margins at its half-width.

Predicates must be affine in the signals, plus norm / abs / max / min of piecewise-affine
arguments (nested: max and min of anything encodable, norms of affine arguments or of
non-affine ones whose sign interval bounds fix, as the signed distances of regions need).
Norms are replaced by polygons with ``facets`` sides per plane (nested for 3 or more
arguments), in the direction that keeps the bound sound: an over-estimate of the norm where it
is subtracted (``norm(p) <= c``: linear rows, an inner approximation of the ball), an
under-estimate where it is added (``norm(p) >= c``: binaries, the complement of a polygon
circumscribing the ball). Each level errs by at most a factor cos(pi / facets).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection, Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import SpecError
from ..stl import ast
from ..stl.analysis import interval_steps
from .milp import LinExpr, Milp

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


class NotEncodableError(SpecError):
    """A predicate or expression the MILP cannot encode."""


class StlEncoder:
    """Encodes formulas over one trace: ``columns[name][k]`` is each table column at step k."""

    def __init__(
        self,
        milp: Milp,
        columns: Mapping[str, Sequence[Bounded | float]],
        signals: Mapping[str, ast.Expr],
        length: int,
        dt: float,
        *,
        facets: int = 16,
        text: str | None = None,
        source: str | None = None,
        surrogates: bool = False,
    ) -> None:
        """``surrogates``: encode region tests by their piecewise-affine surrogates
        (``ast.Predicate.surrogate``: far fewer binaries; for a seed, not a bound)."""
        if facets < 4:
            raise SpecError(f"the norm polygons need at least 4 facets, got {facets}")
        self.milp = milp
        self.columns = columns
        self.signals = signals
        self.n = length
        self.dt = dt
        self.facets = int(facets)
        self.surrogates = bool(surrogates)
        self.text = text
        self.source = source
        self._memo: dict[tuple[ast.Formula, int, frozenset[int] | None], list[Value]] = {}
        #: while a demand-driven encode runs: the steps wanted of each (sub-formula, sign)
        self._demand: dict[tuple[ast.Formula, int], set[int]] | None = None
        self._atoms: dict[tuple[object, ...], Bounded] = {}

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
        lo, hi = self.bounds(expr)
        return Bounded(expr, lo, hi)

    # ------------------------------------------------------------------ min / max
    def _pair_mean(self, items: Sequence[Bounded], *, upper: bool) -> Bounded | None:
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
            _check_used(v)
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
        pair = self._pair_mean(items, upper=True)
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
            _check_used(v)
            if isinstance(v, float):
                if v == INF:
                    return INF
                if v == -INF:
                    continue
            kept.append(v)
        if not kept:
            return -INF
        if all(isinstance(v, float) for v in kept):
            return float(max(kept))  # type: ignore[type-var]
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

    # ------------------------------------------------------------------ formulas
    def encode(
        self, node: ast.Formula, sign: int = 1, steps: Iterable[int] | None = None
    ) -> list[Value]:
        """Encoded robustness of ``node`` (sign = 1) or of its negation (sign = -1), per step.

        ``steps``: the steps whose values are wanted (default: all). Only what those need is
        encoded (a spec is judged at t = 0: ``F phi`` there is one max over the trace, not a
        running max with a binary at every step); the other entries are ``UNUSED``."""
        if steps is None:
            demand = None
        else:
            wanted = {int(k) for k in steps}
            if any(not 0 <= k < self.n for k in wanted):
                raise ValueError(f"steps must lie in [0, {self.n - 1}], got {sorted(wanted)}")
            demand = {}
            self._propagate(node, sign, wanted, demand)
        saved, self._demand = self._demand, demand
        try:
            return self._value(node, sign)
        finally:
            self._demand = saved

    def _value(self, node: ast.Formula, sign: int) -> list[Value]:
        need = None if self._demand is None else frozenset(self._demand.get((node, sign), ()))
        key = (node, sign, need)
        if key not in self._memo:
            self._memo[key] = self._encode(node, sign, need)
        return self._memo[key]

    @staticmethod
    def _equivalent(node: ast.Formula) -> tuple[ast.Formula, int] | None:
        """The formula (and sign factor) that ``node`` is encoded as, for the operators
        encoded through others; None for the rest."""
        if isinstance(node, ast.Predicate) and node.rel == "==":
            # -|a - b| = min(a - b, b - a): the conjunction of a >= b and a <= b, exactly
            return ast.And((ast.Predicate(node.left, ">=", node.right, node.span),
                            ast.Predicate(node.left, "<=", node.right, node.span))), 1
        if isinstance(node, ast.Implies):
            return ast.Or((ast.Not(node.left), node.right)), 1
        if isinstance(node, ast.Iff):
            a, b = node.left, node.right
            return ast.And((ast.Or((ast.Not(a), b)), ast.Or((a, ast.Not(b))))), 1
        if isinstance(node, ast.Release):
            return ast.Until(node.interval, ast.Not(node.left), ast.Not(node.right)), -1
        return None

    def _propagate(self, node: ast.Formula, sign: int, steps: set[int],
                   demand: dict[tuple[ast.Formula, int], set[int]]) -> None:
        """Record in ``demand`` the steps of every sub-formula that ``steps`` of ``node``
        need (mirrors ``_encode``)."""
        have = demand.setdefault((node, sign), set())
        new = steps - have
        if not new:
            return
        have |= new
        n = self.n
        same = self._equivalent(node)
        if same is not None:
            self._propagate(same[0], sign * same[1], new, demand)
        elif isinstance(node, ast.Not):
            self._propagate(node.operand, -sign, new, demand)
        elif isinstance(node, (ast.And, ast.Or)):
            for op in node.operands:
                self._propagate(op, sign, new, demand)
        elif isinstance(node, ast.UNARY_TEMPORAL):
            span = interval_steps(node.interval, self.dt, text=self.text)
            future = isinstance(node, (ast.Eventually, ast.Always))
            self._propagate(node.operand, sign, set().union(
                *(_window_steps(t, span.lo, span.hi, n, future) for t in new)), demand)
        elif isinstance(node, (ast.Until, ast.Since)):  # the chains read every step
            for op in (node.left, node.right):
                self._propagate(op, sign, set(range(n)), demand)

    def _encode(self, node: ast.Formula, sign: int, need: frozenset[int] | None) -> list[Value]:
        n = self.n
        if need is not None and not need:  # read by nobody (a window that reads no step)
            return [UNUSED] * n
        live = [need is None or k in need for k in range(n)]
        if isinstance(node, ast.Constant):
            value = INF if node.value == (sign > 0) else -INF
            return [value if live[k] else UNUSED for k in range(n)]
        same = self._equivalent(node)
        if same is not None:
            return self._value(same[0], sign * same[1])
        if isinstance(node, ast.Predicate):
            if self.surrogates and node.surrogate is not None:
                node = ast.Predicate(node.surrogate, node.rel, node.right, node.span)
            return [self.predicate(node, sign, k) if live[k] else UNUSED for k in range(n)]
        if isinstance(node, ast.FormulaRef):
            raise SpecError(f"unresolved formula reference '{node.name}'")
        if isinstance(node, ast.Not):
            return self._value(node.operand, -sign)
        if isinstance(node, (ast.And, ast.Or)):
            parts = [self._value(op, sign) for op in node.operands]
            use_min = isinstance(node, ast.And) == (sign > 0)
            combine = self.vmin if use_min else self.vmax
            return [combine([p[k] for p in parts]) if live[k] else UNUSED for k in range(n)]
        if isinstance(node, ast.UNARY_TEMPORAL):
            values = self._value(node.operand, sign)
            steps = interval_steps(node.interval, self.dt, text=self.text)
            is_max = isinstance(node, (ast.Eventually, ast.Once)) == (sign > 0)
            future = isinstance(node, (ast.Eventually, ast.Always))
            return self.window(values, steps.lo, steps.hi, is_max, future, need)
        if isinstance(node, (ast.Until, ast.Since)):
            phi = self._value(node.left, sign)
            psi = self._value(node.right, sign)
            steps = interval_steps(node.interval, self.dt, text=self.text)
            out = self.until(phi, psi, steps.lo, steps.hi, sign, isinstance(node, ast.Until))
            return [v if live[k] else UNUSED for k, v in enumerate(out)]
        raise TypeError(f"not a formula node: {node!r}")

    def window(
        self, values: list[Value], lo: int, hi: int | None, is_max: bool, future: bool,
        need: Collection[int] | None = None,
    ) -> list[Value]:
        """max (or min) over t + [lo, hi] (future, clamped) or t - [lo, hi] (past, clipped),
        at the steps ``need`` (default all; the others are ``UNUSED``).

        An unbounded window is one running combine (a binary per step for a max) where many
        steps are wanted, and one combine per wanted step over its whole window where that is
        no more operands: there a max is a single choice among the steps (binaries that sum
        to 1), whose relaxation the solver tightens far better than a chain of pairs."""
        n = self.n
        combine = self.vmax if is_max else self.vmin
        empty = -INF if is_max else INF
        targets = sorted(range(n) if need is None else need)
        out: list[Value] = [UNUSED] * n
        windows = {t: _window_steps(t, lo, hi, n, future) for t in targets}
        unbounded = hi is None or hi >= n - 1
        if unbounded and targets:
            span = set().union(*windows.values())
            if sum(len(w) for w in windows.values()) > len(span):
                # a running combine over the span, then a shift by lo
                acc: dict[int, Value] = {}
                order = sorted(span, reverse=future)
                prev: Value | None = None
                for k in order:
                    prev = values[k] if prev is None else combine([values[k], prev])
                    acc[k] = prev
                for t in targets:
                    if not windows[t]:
                        out[t] = empty
                    else:
                        out[t] = acc[min(windows[t])] if future else acc[max(windows[t])]
                return out
        for t in targets:
            idx = sorted(windows[t])
            out[t] = combine([values[i] for i in idx]) if idx else empty
        return out

    def until(
        self,
        phi: list[Value],
        psi: list[Value],
        lo: int,
        hi: int | None,
        sign: int,
        future: bool,
    ) -> list[Value]:
        """phi U psi (future) / phi S psi (past) as chains of x -> min(phi, max(psi, x)).

        For sign = -1 the operands are the negated encodings and the chain is its dual,
        x -> max(phi, min(psi, x)) from +inf.
        """
        n = self.n
        outer, inner = (self.vmin, self.vmax) if sign > 0 else (self.vmax, self.vmin)
        start: Value = -INF if sign > 0 else INF

        def step(i: int, x: Value) -> Value:
            return outer([phi[i], inner([psi[i], x])])

        unbounded = hi is None or hi >= n - 1
        chain: list[Value] = [start] * n
        if unbounded:
            x = start
            order = range(n - 1, -1, -1) if future else range(n)
            for i in order:
                x = step(i, x)
                chain[i] = x
        out: list[Value] = []
        for t in range(n):
            if future:
                first = min(t + lo, n - 1)
                if unbounded:
                    value = chain[first]
                else:
                    x = start
                    for i in range(min(t + hi, n - 1), first - 1, -1):
                        x = step(i, x)
                    value = x
                head = sorted({min(t + j, n - 1) for j in range(lo)})
            else:
                latest = t - lo
                if latest < 0:
                    out.append(start)
                    continue
                if unbounded:
                    value = chain[latest]
                else:
                    x = start
                    for i in range(max(t - hi, 0), latest + 1):
                        x = step(i, x)
                    value = x
                head = [t - j for j in range(lo) if t - j >= 0]
            out.append(outer([*(phi[i] for i in head), value]) if head else value)
        return out

    # ------------------------------------------------------------------ predicates
    def predicate(self, node: ast.Predicate, sign: int, k: int) -> Value:
        """A lower bound of the predicate's margin (sign = 1) or of its negation, at step k."""
        greater = node.rel in (">", ">=")
        scale = float(sign if greater else -sign)  # margin = scale * (left - right)
        affine, atoms = self.linearize(node.left, scale, k, node)
        right, right_atoms = self.linearize(node.right, -scale, k, node)
        total = affine + right
        for coef, atom in [*atoms, *right_atoms]:
            bound = self.atom_bound(atom, k, lower=coef > 0, node=node)
            total = total + bound.expr * coef
        if total.is_constant:
            return float(total.const)
        return (self.bounded(total),)

    def linearize(
        self, expr: ast.Expr, scale: float, k: int, where: ast.Predicate
    ) -> tuple[LinExpr, list[tuple[float, ast.Call]]]:
        """scale * expr as an affine part plus coefficient * atom terms (norm, abs, max, min)."""
        constant = self.constant(expr, k)
        if constant is not None:
            return LinExpr(const=scale * constant), []
        if isinstance(expr, ast.Name):
            if expr.name in self.signals:
                return self.linearize(self.signals[expr.name], scale, k, where)
            cell = self.columns[expr.name][k]
            if isinstance(cell, float):
                return LinExpr(const=scale * cell), []
            return cell.expr * scale, []
        if isinstance(expr, ast.Negate):
            return self.linearize(expr.operand, -scale, k, where)
        if isinstance(expr, ast.BinaryOp):
            if expr.op in "+-":
                a, atoms_a = self.linearize(expr.left, scale, k, where)
                b, atoms_b = self.linearize(
                    expr.right, scale if expr.op == "+" else -scale, k, where
                )
                return a + b, [*atoms_a, *atoms_b]
            left_c = self.constant(expr.left, k)
            right_c = self.constant(expr.right, k)
            if expr.op == "*" and left_c is not None:
                return self.linearize(expr.right, scale * left_c, k, where)
            if expr.op == "*" and right_c is not None:
                return self.linearize(expr.left, scale * right_c, k, where)
            if expr.op == "/" and right_c is not None and right_c != 0:
                return self.linearize(expr.left, scale / right_c, k, where)
            raise self.refuse(where, f"'{expr.op}' of two non-constant expressions is not linear")
        if isinstance(expr, ast.Call) and expr.function in ("norm", "abs", "max", "min"):
            for arg in expr.args:
                self.linearize(arg, 1.0, k, where)  # refuses what is not piecewise affine
            return LinExpr(), [(scale, expr)] if scale != 0 else []
        if isinstance(expr, ast.Call):
            raise self.refuse(where, f"{expr.function}() of a signal is not linear")
        raise TypeError(f"not an expression node: {expr!r}")

    def constant(self, expr: ast.Expr, k: int) -> float | None:
        """The value of an expression that involves no variable at step k, else None."""
        if isinstance(expr, ast.Number):
            return float(expr.value)
        if isinstance(expr, ast.Name):
            if expr.name in self.signals:
                return self.constant(self.signals[expr.name], k)
            cell = self.columns[expr.name][k]
            return cell if isinstance(cell, float) else None
        if isinstance(expr, ast.Negate):
            v = self.constant(expr.operand, k)
            return None if v is None else -v
        if isinstance(expr, ast.BinaryOp):
            a, b = self.constant(expr.left, k), self.constant(expr.right, k)
            if a is None or b is None:
                return None
            with np.errstate(all="ignore"):
                ops: dict[str, Callable[[float, float], float]] = {
                    "+": lambda p, q: p + q,
                    "-": lambda p, q: p - q,
                    "*": lambda p, q: p * q,
                    "/": lambda p, q: float(np.divide(p, q)),
                    "^": lambda p, q: float(np.power(p, q)),
                }
                return float(ops[expr.op](a, b))
        if isinstance(expr, ast.Call):
            args = [self.constant(a, k) for a in expr.args]
            if any(a is None for a in args):
                return None
            vals = np.asarray(args, float)
            with np.errstate(all="ignore"):
                fn = {
                    "abs": lambda v: abs(v[0]),
                    "sqrt": lambda v: np.sqrt(v[0]),
                    "exp": lambda v: np.exp(v[0]),
                    "log": lambda v: np.log(v[0]),
                    "sin": lambda v: np.sin(v[0]),
                    "cos": lambda v: np.cos(v[0]),
                    "min": np.min,
                    "max": np.max,
                    "norm": lambda v: np.sqrt(np.sum(v * v)),
                }[expr.function]
                return float(fn(vals))
        return None

    def refuse(self, node: ast.Predicate, why: str) -> NotEncodableError:
        span = node.span
        return NotEncodableError(
            f"the mixed-integer baseline cannot encode this predicate: {why}",
            text=self.text,
            line=span.line if span else None,
            column=span.column if span else None,
            source=self.source,
        )

    # ------------------------------------------------------------------ nonlinear atoms
    def atom_bound(self, atom: ast.Call, k: int, *, lower: bool, node: ast.Predicate) -> Bounded:
        """A variable below (``lower``) or above the atom's value at step k.

        Arguments that are themselves non-affine (``norm(max(x - 1, 0), y)``, as regions
        desugar to) are bounded recursively in the direction that keeps the result sound: max
        and min increase with every argument; a norm increases with |argument|, so a non-affine
        argument must have a known sign (from interval bounds) to be bounded at all.
        """
        key = (atom, k, lower)
        if key in self._atoms:
            return self._atoms[key]
        f = atom.function
        if f == "abs":
            f = "norm"
        if f == "norm":
            args = [self.magnitude_bound(a, k, lower=lower, node=node, function=atom.function)
                    for a in atom.args]
            out = self.norm_lower(args) if lower else self.norm_upper(args)
        elif f == "max":
            args = [self.expr_bound(a, k, lower=lower, node=node) for a in atom.args]
            out = self.max_lower(args) if lower else self.max_upper(args)
        else:  # min(a) = -max(-a)
            args = [self.expr_bound(a, k, lower=lower, node=node) for a in atom.args]
            neg = [Bounded(-b.expr, -b.hi, -b.lo) for b in args]
            inner = self.max_upper(neg) if lower else self.max_lower(neg)
            out = Bounded(-inner.expr, -inner.hi, -inner.lo)
        self._atoms[key] = out
        return out

    def expr_bound(self, expr: ast.Expr, k: int, *, lower: bool, node: ast.Predicate) -> Bounded:
        """An expression at or below (``lower``) / at or above its value at step k."""
        scale = 1.0 if lower else -1.0
        total, atoms = self.linearize(expr, scale, k, node)  # scale * expr
        for coef, atom in atoms:
            total = total + self.atom_bound(atom, k, lower=coef > 0, node=node).expr * coef
        return self.bounded(total if lower else -total)

    def magnitude_bound(
        self, expr: ast.Expr, k: int, *, lower: bool, node: ast.Predicate, function: str
    ) -> Bounded:
        """For a norm: the argument itself if affine, else a bound on |argument| of fixed sign
        (a lower bound that is >= 0, or an upper bound)."""
        affine, atoms = self.linearize(expr, 1.0, k, node)
        if not atoms:
            return self.bounded(affine)
        lo, hi = self.interval(expr, k, node)
        if lo >= 0:
            sign = 1.0
        elif hi <= 0:
            sign = -1.0
        else:
            raise self.refuse(node, f"{function}() of a non-affine argument whose sign is not "
                              "fixed")
        signed = expr if sign > 0 else ast.Negate(expr)
        bound = self.expr_bound(signed, k, lower=lower, node=node)
        if lower and bound.lo < 0:  # |arg| >= max(bound, 0) >= 0 keeps the norm's bound sound
            bound = self.max_lower([bound, Bounded(LinExpr(), 0.0, 0.0)])
        return bound

    def interval(self, expr: ast.Expr, k: int, node: ast.Predicate) -> tuple[float, float]:
        """Sound [lo, hi] of an expression at step k over the variable box (no new rows)."""
        constant = self.constant(expr, k)
        if constant is not None:
            return constant, constant
        affine, atoms = self.linearize(expr, 1.0, k, node)
        lo, hi = (affine.const, affine.const) if affine.is_constant else self.bounds(affine)
        for coef, atom in atoms:
            a, b = self.atom_interval(atom, k, node)
            ends = [coef * a, coef * b]
            lo += min(ends)
            hi += max(ends)
        return lo, hi

    def atom_interval(self, atom: ast.Call, k: int, node: ast.Predicate) -> tuple[float, float]:
        pairs = [self.interval(a, k, node) for a in atom.args]
        if atom.function == "max":
            return max(p[0] for p in pairs), max(p[1] for p in pairs)
        if atom.function == "min":
            return min(p[0] for p in pairs), min(p[1] for p in pairs)
        near = [0.0 if lo <= 0 <= hi else min(abs(lo), abs(hi)) for lo, hi in pairs]
        far = [max(abs(lo), abs(hi)) for lo, hi in pairs]
        return math.sqrt(sum(x * x for x in near)), math.sqrt(sum(x * x for x in far))

    def max_lower(self, args: list[Bounded]) -> Bounded:
        v = self.vmax([(b,) for b in args])
        if isinstance(v, float):
            return Bounded(LinExpr(const=v), v, v)
        return v[0] if len(v) == 1 else self._as_var(v)

    def max_upper(self, args: list[Bounded]) -> Bounded:
        pair = self._pair_mean(args, upper=False)  # max(a, b) >= (a + b) / 2
        lo = max(b.lo for b in args) if pair is None else pair.lo
        hi = max(b.hi for b in args)
        s = self.milp.var(lo, hi)
        for b in args:
            self.milp.at_most(b.expr - LinExpr.var(s))
        return Bounded(LinExpr.var(s), lo, hi)

    def _as_var(self, items: tuple[Bounded, ...]) -> Bounded:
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
        directions = one if len(args) == 1 else _directions(self.facets, full)[0]
        hi = math.sqrt(sum(max(abs(b.lo), abs(b.hi)) ** 2 for b in args))
        rows = [sum((b.expr * w for b, w in zip(args, dvec)), LinExpr()) for dvec in directions]
        candidates = [self.bounded(r) for r in rows]
        # a facet that is never positive is never needed: l = 0 is always allowed
        live = [c for c in candidates if c.hi > 0]
        if not live:
            return Bounded(LinExpr(), 0.0, 0.0)
        v = self.vmax([(c,) for c in live])
        if isinstance(v, float):
            return Bounded(LinExpr(const=max(v, 0.0)), max(v, 0.0), max(v, 0.0))
        b = v[0] if len(v) == 1 else self._as_var(v)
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


def _window_steps(t: int, lo: int, hi: int | None, n: int, future: bool) -> set[int]:
    """The steps a window t + [lo, hi] (future, clamped to the trace) or t - [lo, hi]
    (past, clipped at 0) reads; hi None (or past the trace) is unbounded."""
    if future:
        last = n - 1 if hi is None else min(t + hi, n - 1)
        return set(range(min(t + lo, n - 1), last + 1))
    first = 0 if hi is None else max(t - hi, 0)
    return set(range(first, t - lo + 1))


def _check_used(v: Value) -> None:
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
