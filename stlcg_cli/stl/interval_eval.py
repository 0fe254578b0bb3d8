"""Robustness bounds from signal intervals, in NumPy: every trace inside the intervals has its
robustness inside the bounds returned.

Each signal is given as a (lo, hi) pair of (N,) traces. Expressions are bounded by interval
arithmetic; predicates' margins by the difference of their sides' bounds. Every STL operator
is monotone non-decreasing in each operand (negation decreasing), so evaluating the formula's
exact semantics on the lower traces (swapped under each negation) bounds the robustness from
below, and on the upper traces from above. The temporal operators are the NumPy evaluator's
own windows and clamp chains. NaN (an undefined bound) is read as the widest bound.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from . import ast
from .analysis import Steps, interval_steps
from .numpy_eval import CLAMP, MAX, MIN, Monoid, clamp_elements, future_window, past_window

#: A bound: lower and upper traces (or scalars for constants).
Bound = tuple[np.ndarray, np.ndarray]


class IntervalEvaluator:
    """Bounds formulas over one box of traces (memoised per node)."""

    def __init__(self, leaves: Mapping[str, Bound], signals: Mapping[str, ast.Expr], n: int,
                 dt: float, *, text: str | None = None) -> None:
        self.leaves = leaves
        self.signals = signals
        self.n = n
        self.dt = dt
        self.text = text
        self._memo: dict[ast.Formula, Bound] = {}
        self._signals: dict[str, Bound] = {}

    # ------------------------------------------------------------------ formulas
    def formula(self, node: ast.Formula) -> Bound:
        """(lo, hi) robustness traces of ``node``, each (N,)."""
        hit = self._memo.get(node)
        if hit is None:
            hit = self._formula(node)
            self._memo[node] = hit
        return hit

    def _formula(self, node: ast.Formula) -> Bound:
        n = self.n
        if isinstance(node, ast.Constant):
            full = np.full(n, np.inf if node.value else -np.inf)
            return full, full
        if isinstance(node, ast.Predicate):
            left, right = self.expression(node.left), self.expression(node.right)
            if node.rel in (">", ">="):
                lo, hi = _sub(left, right)
            elif node.rel in ("<", "<="):
                lo, hi = _sub(right, left)
            else:  # 0 - |a - b|
                near, far = _abs(_sub(left, right))
                lo, hi = -far, -near
            return _full(lo, n, -np.inf), _full(hi, n, np.inf)
        if isinstance(node, ast.Not):
            lo, hi = self.formula(node.operand)
            return -hi, -lo
        if isinstance(node, (ast.And, ast.Or)):
            reduce = np.minimum if isinstance(node, ast.And) else np.maximum
            parts = [self.formula(op) for op in node.operands]
            lo, hi = parts[0]
            for part_lo, part_hi in parts[1:]:
                lo, hi = reduce(lo, part_lo), reduce(hi, part_hi)
            return lo, hi
        if isinstance(node, ast.Implies):
            return self.formula(ast.Or((ast.Not(node.left), node.right)))
        if isinstance(node, ast.Iff):
            a, b = node.left, node.right
            return self.formula(ast.And((ast.Or((ast.Not(a), b)), ast.Or((a, ast.Not(b))))))
        if isinstance(node, ast.UNARY_TEMPORAL):
            lo, hi = self.formula(node.operand)
            steps = self.steps(node.interval)
            future = isinstance(node, (ast.Eventually, ast.Always))
            monoid = MAX if isinstance(node, (ast.Eventually, ast.Once)) else MIN
            return (self._window(lo, steps, future, monoid),
                    self._window(hi, steps, future, monoid))
        if isinstance(node, ast.BINARY_TEMPORAL):
            (alo, ahi), (blo, bhi) = self.formula(node.left), self.formula(node.right)
            steps = self.steps(node.interval)
            if isinstance(node, ast.Release):  # -((not a) U (not b)): increasing in a, b
                return (-self._until(-alo, -blo, steps, True),
                        -self._until(-ahi, -bhi, steps, True))
            future = isinstance(node, ast.Until)
            return (self._until(alo, blo, steps, future), self._until(ahi, bhi, steps, future))
        raise TypeError(f"not a formula node: {node!r}")

    def steps(self, interval: ast.Interval) -> Steps:
        return interval_steps(interval, self.dt, text=self.text)

    def _window(self, x: np.ndarray, steps: Steps, future: bool, monoid: Monoid) -> np.ndarray:
        reduce = future_window if future else past_window
        return reduce((x,), steps.lo, steps.hi, monoid)[0]

    def _until(self, phi: np.ndarray, psi: np.ndarray, steps: Steps,
               future: bool) -> np.ndarray:
        """The NumPy evaluator's until / since (see ``numpy_eval``)."""
        reduce = future_window if future else past_window
        value = reduce(clamp_elements(phi, psi), steps.lo, steps.hi, CLAMP)[0]
        if steps.lo > 0:
            head = self._window(phi, Steps(0, steps.lo - 1), future, MIN)
            joined = np.minimum(head, value)
            value = joined if future else np.where(np.arange(self.n) >= steps.lo, joined,
                                                   value)
        return value

    # ------------------------------------------------------------------ expressions
    def expression(self, node: ast.Expr) -> Bound:
        """(lo, hi) of an expression: traces or scalars."""
        if isinstance(node, ast.Number):
            v = np.float64(node.value)
            return np.asarray(v), np.asarray(v)
        if isinstance(node, ast.Name):
            if node.name in self.leaves:
                return self.leaves[node.name]
            if node.name not in self._signals:
                self._signals[node.name] = self.expression(self.signals[node.name])
            return self._signals[node.name]
        if isinstance(node, ast.Negate):
            lo, hi = self.expression(node.operand)
            return -hi, -lo
        if isinstance(node, ast.BinaryOp):
            a, b = self.expression(node.left), self.expression(node.right)
            return _clean(_BINARY[node.op](a, b))
        if isinstance(node, ast.Call):
            args = [self.expression(a) for a in node.args]
            if node.function in _UNARY:
                return _clean(_UNARY[node.function](args[0]))
            if node.function == "min":
                return (_reduce(np.minimum, [a[0] for a in args]),
                        _reduce(np.minimum, [a[1] for a in args]))
            if node.function == "max":
                return (_reduce(np.maximum, [a[0] for a in args]),
                        _reduce(np.maximum, [a[1] for a in args]))
            if node.function == "norm":
                mags = [_abs(a) for a in args]
                return (np.sqrt(_reduce(np.add, [m[0] ** 2 for m in mags])),
                        np.sqrt(_reduce(np.add, [m[1] ** 2 for m in mags])))
        raise TypeError(f"not an expression node: {node!r}")


def _full(x: np.ndarray, n: int, nan: float) -> np.ndarray:
    out = np.broadcast_to(np.asarray(x, np.float64), (n,)).copy()
    out[np.isnan(out)] = nan
    return out


def _clean(bound: Bound) -> Bound:
    """NaN (an undefined bound) as the widest bound."""
    lo, hi = (np.asarray(b, np.float64) for b in bound)
    return np.where(np.isnan(lo), -np.inf, lo), np.where(np.isnan(hi), np.inf, hi)


def _reduce(fn: Callable[[np.ndarray, np.ndarray], np.ndarray], xs: list[np.ndarray]
            ) -> np.ndarray:
    out = xs[0]
    for x in xs[1:]:
        out = fn(out, x)
    return out


def _add(a: Bound, b: Bound) -> Bound:
    return a[0] + b[0], a[1] + b[1]


def _sub(a: Bound, b: Bound) -> Bound:
    return a[0] - b[1], a[1] - b[0]


def _mul(a: Bound, b: Bound) -> Bound:
    with np.errstate(invalid="ignore"):
        products = [a[i] * b[j] for i in (0, 1) for j in (0, 1)]
    stacked = np.stack(np.broadcast_arrays(*products))
    if np.isnan(stacked).any():  # 0 * inf: nothing known
        stacked = np.where(np.isnan(stacked), np.inf, stacked)
        lo = np.min(np.where(np.isinf(stacked) & (stacked > 0), -np.inf, stacked), axis=0)
        return lo, np.max(stacked, axis=0)
    return np.min(stacked, axis=0), np.max(stacked, axis=0)


def _div(a: Bound, b: Bound) -> Bound:
    lo, hi = np.broadcast_arrays(np.asarray(b[0], float), np.asarray(b[1], float))
    spans_zero = (lo <= 0) & (hi >= 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = (np.where(spans_zero, -np.inf, 1.0 / hi), np.where(spans_zero, np.inf, 1.0 / lo))
    return _mul(a, inv)


def _pow(a: Bound, b: Bound) -> Bound:
    exponent = np.asarray(b[0], float)
    if exponent.ndim == 0 and float(b[0]) == float(b[1]) and float(exponent).is_integer():
        p = int(exponent)
        lo, hi = np.asarray(a[0], float), np.asarray(a[1], float)
        if p >= 0 and p % 2 == 0:
            m_lo, m_hi = _abs(a)
            return m_lo ** p, m_hi ** p
        if p >= 0:
            return lo ** p, hi ** p
    base_lo = np.asarray(a[0], float)
    if np.all(base_lo > 0):  # a positive base: monotone in each argument's sign
        with np.errstate(all="ignore"):
            corners = [a[i] ** b[j] for i in (0, 1) for j in (0, 1)]
        stacked = np.stack(np.broadcast_arrays(*corners))
        return np.min(stacked, axis=0), np.max(stacked, axis=0)
    return np.asarray(-np.inf), np.asarray(np.inf)


def _abs(a: Bound) -> Bound:
    lo, hi = np.asarray(a[0], float), np.asarray(a[1], float)
    spans = (lo <= 0) & (hi >= 0)
    low = np.where(spans, 0.0, np.minimum(np.abs(lo), np.abs(hi)))
    return low, np.maximum(np.abs(lo), np.abs(hi))


def _monotone(fn: Callable[[np.ndarray], np.ndarray]) -> Callable[[Bound], Bound]:
    def out(a: Bound) -> Bound:
        with np.errstate(all="ignore"):
            return fn(np.asarray(a[0], float)), fn(np.asarray(a[1], float))

    return out


def _periodic(a: Bound) -> Bound:
    return np.asarray(-1.0), np.asarray(1.0)


def _sqrt(a: Bound) -> Bound:
    return np.sqrt(np.maximum(np.asarray(a[0], float), 0.0)), np.sqrt(
        np.maximum(np.asarray(a[1], float), 0.0))


def _log(a: Bound) -> Bound:
    with np.errstate(all="ignore"):
        lo = np.asarray(a[0], float)
        return (np.where(lo > 0, np.log(np.where(lo > 0, lo, 1.0)), -np.inf),
                np.log(np.asarray(a[1], float)))


_BINARY: dict[str, Callable[[Bound, Bound], Bound]] = {
    "+": _add, "-": _sub, "*": _mul, "/": _div, "^": _pow,
}
_UNARY: dict[str, Callable[[Bound], Bound]] = {
    "abs": _abs, "sqrt": _sqrt, "exp": _monotone(np.exp), "log": _log,
    "sin": _periodic, "cos": _periodic,
}
