"""Encode the exact STL robustness of a trace of MILP variables as mixed-integer constraints.

The encoding is the robustness *lower bound* of Sadraddini and Belta (2015): every encoded
value v of a sub-formula satisfies v <= rho (so a plan the MILP accepts with value r really has
robustness >= r), and for every plan some choice of the binaries makes v = rho, so maximising
gives the exact optimum. Negations are pushed to the predicates (``sign``). And and or are the
min and max of their operands, temporal operators those over their windows: unbounded windows
and until use the O(N) recursions F(t) = max(phi(t), F(t + 1)) and
U(t) = min(phi(t), max(psi(t), U(t + 1))); bounded windows enumerate theirs, O(N w).

Three layers: ``mip_values`` holds the encoded values and the rows for their min, max and
norms (big-M constants from interval bounds, norms as polygons); ``mip_predicates`` encodes
predicates (affine parts plus bounded nonlinear atoms, the rest refused with its location);
this module walks the formula tree (and re-exports the types and the error its callers see).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from ..errors import SpecError
from ..stl import ast
from ..stl.analysis import interval_steps
from .milp import Milp
from .mip_predicates import NotEncodableError as NotEncodableError
from .mip_predicates import PredicateEncoder
from .mip_values import INF, ValueEncoder
from .mip_values import Bounded as Bounded
from .mip_values import Value as Value
from .mip_values import value_at as value_at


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
        self.milp = milp
        self.values = ValueEncoder(milp, facets=facets)
        self.predicates = PredicateEncoder(self.values, columns, signals, text=text,
                                           source=source)
        self.n = length
        self.dt = dt
        self.surrogates = bool(surrogates)
        self._memo: dict[tuple[ast.Formula, int], list[Value]] = {}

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
    def encode(self, node: ast.Formula, sign: int = 1) -> list[Value]:
        """Encoded robustness of ``node`` (sign = 1) or of its negation (sign = -1), per step."""
        key = (node, sign)
        if key not in self._memo:
            self._memo[key] = self._encode(node, sign)
        return self._memo[key]

    def _encode(self, node: ast.Formula, sign: int) -> list[Value]:
        n = self.n
        if isinstance(node, ast.Constant):
            value = INF if node.value == (sign > 0) else -INF
            return [value] * n
        if isinstance(node, ast.Predicate) and node.rel == "==":
            # -|a - b| = min(a - b, b - a): the conjunction of a >= b and a <= b, exactly
            both = ast.And((ast.Predicate(node.left, ">=", node.right, node.span),
                            ast.Predicate(node.left, "<=", node.right, node.span)))
            return self.encode(both, sign)
        if isinstance(node, ast.Predicate):
            if self.surrogates and node.surrogate is not None:
                node = ast.Predicate(node.surrogate, node.rel, node.right, node.span)
            return [self.predicate(node, sign, k) for k in range(n)]
        if isinstance(node, ast.FormulaRef):
            raise SpecError(f"unresolved formula reference '{node.name}'")
        if isinstance(node, ast.Not):
            return self.encode(node.operand, -sign)
        if isinstance(node, (ast.And, ast.Or)):
            parts = [self.encode(op, sign) for op in node.operands]
            use_min = isinstance(node, ast.And) == (sign > 0)
            combine = self.values.vmin if use_min else self.values.vmax
            return [combine([p[k] for p in parts]) for k in range(n)]
        if isinstance(node, ast.Implies):
            return self.encode(ast.Or((ast.Not(node.left), node.right)), sign)
        if isinstance(node, ast.Iff):
            a, b = node.left, node.right
            both = ast.And((ast.Or((ast.Not(a), b)), ast.Or((a, ast.Not(b)))))
            return self.encode(both, sign)
        if isinstance(node, ast.UNARY_TEMPORAL):
            values = self.encode(node.operand, sign)
            steps = interval_steps(node.interval, self.dt, text=self.text)
            is_max = isinstance(node, (ast.Eventually, ast.Once)) == (sign > 0)
            future = isinstance(node, (ast.Eventually, ast.Always))
            return self.window(values, steps.lo, steps.hi, is_max, future)
        if isinstance(node, ast.Release):
            dual = ast.Until(node.interval, ast.Not(node.left), ast.Not(node.right))
            return self.encode(dual, -sign)
        if isinstance(node, (ast.Until, ast.Since)):
            phi = self.encode(node.left, sign)
            psi = self.encode(node.right, sign)
            steps = interval_steps(node.interval, self.dt, text=self.text)
            return self.until(phi, psi, steps.lo, steps.hi, sign, isinstance(node, ast.Until))
        raise TypeError(f"not a formula node: {node!r}")

    def window(
        self, values: list[Value], lo: int, hi: int | None, is_max: bool, future: bool
    ) -> list[Value]:
        """max (or min) over t + [lo, hi] (future, clamped) or t - [lo, hi] (past, clipped)."""
        n = self.n
        combine = self.values.vmax if is_max else self.values.vmin
        empty = -INF if is_max else INF
        if hi is None or hi >= n - 1:
            # unbounded (or as good as): one running combine, then a shift by lo
            acc: list[Value] = [empty] * n
            order = range(n - 1, -1, -1) if future else range(n)
            prev: Value | None = None
            for k in order:
                prev = values[k] if prev is None else combine([values[k], prev])
                acc[k] = prev
            if future:
                return [acc[min(t + lo, n - 1)] for t in range(n)]
            return [acc[t - lo] if t - lo >= 0 else empty for t in range(n)]
        out: list[Value] = []
        for t in range(n):
            if future:
                idx = sorted({min(t + j, n - 1) for j in range(lo, hi + 1)})
            else:
                idx = [t - j for j in range(lo, hi + 1) if t - j >= 0]
            out.append(combine([values[i] for i in idx]) if idx else empty)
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
