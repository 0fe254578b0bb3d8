"""Encode the exact STL robustness of a trace of MILP variables as mixed-integer constraints.

The encoding is the robustness *lower bound* of Sadraddini and Belta (2015): every encoded
value v of a sub-formula satisfies v <= rho (so a plan the MILP accepts with value r really has
robustness >= r), and for every plan some choice of the binaries makes v = rho, so maximising
gives the exact optimum. Negations are pushed to the predicates (``sign``). And and or are the
min and max of their operands, temporal operators those over their windows: unbounded windows
and until use the O(N) recursions F(t) = max(phi(t), F(t + 1)) and
U(t) = min(phi(t), max(psi(t), U(t + 1))); bounded windows enumerate theirs, O(N w).
Asked for some steps only (``encode(..., steps=...)``, a spec at t = 0), the encoder builds
only what those steps read, and an unbounded window read at few steps becomes one max over
its whole window there (binaries that sum to 1).

Three layers: ``mip_values`` holds the encoded values and the rows for their min, max and
norms (big-M constants from interval bounds, norms as polygons); ``mip_predicates`` encodes
predicates (affine parts plus bounded nonlinear atoms, the rest refused with its location);
this module walks the formula tree (and re-exports the types and the error its callers see).
"""

from __future__ import annotations

from collections.abc import Collection, Iterable, Mapping, Sequence

from ..errors import SpecError
from ..stl import ast
from ..stl.analysis import interval_steps
from ._milp import Milp
from ._predicates import NotEncodableError as NotEncodableError
from ._predicates import PredicateEncoder
from ._values import INF, UNUSED, ValueEncoder
from ._values import Bounded as Bounded
from ._values import Value as Value
from ._values import value_at as value_at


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
        relax: bool = False,
        margins: Mapping[str, Sequence[float]] | None = None,
    ) -> None:
        """``surrogates``: encode region tests by their piecewise-affine surrogates
        (``ast.Predicate.surrogate``: far fewer binaries, and the same sign).
        ``relax``: norm polygons that over-estimate (``ValueEncoder``), for an upper bound.
        ``margins``: per column and sample, how far the exogenous box can move the column
        either way; every affine term is then encoded at its worst case over the box
        (``PredicateEncoder``)."""
        self.milp = milp
        self.values = ValueEncoder(milp, facets=facets, relax=relax)
        self.predicates = PredicateEncoder(self.values, columns, signals, text=text,
                                           source=source, margins=margins)
        self.n = length
        self.dt = dt
        self.surrogates = bool(surrogates)
        self._memo: dict[tuple[ast.Formula, int, frozenset[int] | None], list[Value]] = {}
        #: while a demand-driven encode runs: the steps wanted of each (sub-formula, sign)
        self._demand: dict[tuple[ast.Formula, int], set[int]] | None = None

    @property
    def text(self) -> str | None:
        """The spec's text: interval and predicate errors are located in it."""
        return self.predicates.text

    @text.setter
    def text(self, value: str | None) -> None:
        self.predicates.text = value

    def predicate(self, node: ast.Predicate, sign: int, k: int) -> Value:
        """A lower bound of the predicate's margin (sign = 1) or of its negation, at step k."""
        return self.predicates.predicate(node, sign, k)

    # ------------------------------------------------------------------ formulas
    def encode(
        self, node: ast.Formula, sign: int = 1, steps: Iterable[int] | None = None
    ) -> list[Value]:
        """Encoded robustness of ``node`` (sign = 1) or of its negation (sign = -1), per step.

        ``steps``: the steps whose values are wanted (default: all). Only what those need is
        encoded (a spec is judged at t = 0: ``F phi`` there is one max over the trace, not a
        running max with a binary at every step); the other entries are ``UNUSED``."""
        demand: dict[tuple[ast.Formula, int], set[int]] | None = None
        if steps is not None:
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
            combine = self.values.vmin if use_min else self.values.vmax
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
        combine = self.values.vmax if is_max else self.values.vmin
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
                prev: Value | None = None
                for k in sorted(span, reverse=future):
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
        vals = self.values
        outer, inner = (vals.vmin, vals.vmax) if sign > 0 else (vals.vmax, vals.vmin)
        start: Value = -INF if sign > 0 else INF

        def step(i: int, x: Value) -> Value:
            return outer([phi[i], inner([psi[i], x])])

        last = n - 1 if hi is None else hi  # the window's far end (steps from t)
        unbounded = last >= n - 1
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
                    for i in range(min(t + last, n - 1), first - 1, -1):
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
                    for i in range(max(t - last, 0), latest + 1):
                        x = step(i, x)
                    value = x
                head = [t - j for j in range(lo) if t - j >= 0]
            out.append(outer([*(phi[i] for i in head), value]) if head else value)
        return out


def _window_steps(t: int, lo: int, hi: int | None, n: int, future: bool) -> set[int]:
    """The steps a window t + [lo, hi] (future, clamped to the trace) or t - [lo, hi]
    (past, clipped at 0) reads; hi None (or past the trace) is unbounded."""
    if future:
        last = n - 1 if hi is None else min(t + hi, n - 1)
        return set(range(min(t + lo, n - 1), last + 1))
    first = 0 if hi is None else max(t - hi, 0)
    return set(range(first, t - lo + 1))
