"""Exact STL robustness in NumPy, with no JAX on the import path.

The same semantics and the same linear-time algorithms as the JAX compiler
(:mod:`stlcg_cli.stl.compile` with :mod:`stlcg_cli.stl.reductions`), evaluated eagerly on
float64 arrays: nothing is traced or compiled, so a new formula costs only its array passes.

* bounded F, G, O, H: van Herk / Gil-Werman windows (block suffix combined with the next
  block's prefix) built from ``np.maximum.accumulate`` / ``np.minimum.accumulate``;
* unbounded windows: one suffix (or, for the past, prefix) accumulate;
* until / since, bounded or not: the clamp monoid x -> min(phi, max(psi, x)), scanned by a
  work-efficient pairwise scan (O(N) work in O(log N) vectorised passes) inside the same
  window decomposition.

Conventions match the JAX path exactly: future windows are clamped to the last sample, past
windows are clipped at sample 0 (empty: -inf for once/since, +inf for historically), until is
non-strict, interval bounds become steps through :func:`~stlcg_cli.stl.analysis.interval_steps`.
Every operation is a min, max, negation or the predicate's arithmetic, so NaN propagates the
way it does in JAX (max/min and clip propagate NaN in both). The window reductions live in
``_numpy_windows`` (re-exported here); this module holds the evaluator and its entry points.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import SpecError, did_you_mean
from . import ast
from ._numpy_windows import CLAMP as CLAMP
from ._numpy_windows import MAX as MAX
from ._numpy_windows import MIN as MIN
from ._numpy_windows import Monoid as Monoid
from ._numpy_windows import NpElems as NpElems
from ._numpy_windows import clamp_elements as clamp_elements
from ._numpy_windows import cumulative as cumulative
from ._numpy_windows import future_window as future_window
from ._numpy_windows import past_window as past_window
from ._numpy_windows import sliding as sliding
from .analysis import Steps, interval_steps, signal_names
from .relations import margin_of

# ----------------------------------------------------------------------------- signals


def stack_signals(signals: Mapping[str, object], names: Sequence[str]) -> np.ndarray:
    """The (N, len(names)) float64 table of named 1-D signals, checked for shape and length.

    Raises SpecError for a missing name, a signal that is not one-dimensional, signals of
    different lengths or an empty trace. With no names the table has N rows (N the length
    of any signal given, or 1) and no columns.
    """
    columns = []
    length = None
    for name in names:
        if name not in signals:
            raise SpecError(f"the trace has no signal '{name}'; it has: {', '.join(signals)}")
        col = np.asarray(signals[name], dtype=float)
        if col.ndim != 1:
            raise SpecError(f"signal '{name}' must be one-dimensional, got shape {col.shape}")
        if length is not None and col.shape[0] != length:
            raise SpecError(
                f"signals differ in length: '{name}' has {col.shape[0]} samples, "
                f"'{names[0]}' has {length}"
            )
        length = col.shape[0]
        columns.append(col)
    if length == 0:
        raise SpecError("the trace is empty: signals need at least one sample")
    if not columns:
        any_signal = next(iter(signals.values()), None)
        length = 1 if any_signal is None else max(1, len(np.asarray(any_signal)))
        return np.zeros((length, 0), dtype=np.float64)
    return np.stack(columns, axis=1)


# ----------------------------------------------------------------------------- expressions

_UNARY: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "abs": np.abs,
    "sqrt": np.sqrt,
    "exp": np.exp,
    "log": np.log,
    "sin": np.sin,
    "cos": np.cos,
}

_BINARY: dict[str, Callable[[np.ndarray, np.ndarray], np.ndarray]] = {
    "+": np.add,
    "-": np.subtract,
    "*": np.multiply,
    "/": np.divide,
    "^": np.power,
}


# ----------------------------------------------------------------------------- formulas


class _Evaluator:
    """Evaluates formula nodes to (N,) robustness traces over one table, memoised per node."""

    def __init__(
        self,
        table: np.ndarray,
        index: Mapping[str, int],
        dt: float,
        text: str | None,
        source: str | None,
    ) -> None:
        self.table = table
        self.n = table.shape[0]
        self.index = index
        self.dt = dt
        self.text = text
        self.source = source
        self._memo: dict[int, tuple[ast.Formula, np.ndarray]] = {}

    def _located(self, message: str, span: ast.Span | None) -> SpecError:
        return SpecError(
            message,
            text=self.text,
            line=span.line if span else None,
            column=span.column if span else None,
            source=self.source,
        )

    def steps(self, interval: ast.Interval) -> Steps:
        try:
            return interval_steps(interval, self.dt, text=self.text)
        except SpecError as err:
            raise err.with_source(self.source) if self.source else err from None

    def trace(self, node: ast.Formula) -> np.ndarray:
        """The robustness of ``node`` at every sample (computed once per node object)."""
        hit = self._memo.get(id(node))
        if hit is not None and hit[0] is node:
            return hit[1]
        out = self._formula(node)
        self._memo[id(node)] = (node, out)
        return out

    def _formula(self, node: ast.Formula) -> np.ndarray:
        if isinstance(node, ast.Constant):
            return np.full(self.n, np.inf if node.value else -np.inf)
        if isinstance(node, ast.Predicate):
            lhs = self.expression(node.left)
            rhs = self.expression(node.right)
            value = margin_of(node.rel)(lhs, rhs)
            return np.broadcast_to(np.asarray(value, dtype=np.float64), (self.n,))
        if isinstance(node, ast.FormulaRef):
            raise self._located(f"unresolved formula reference '{node.name}'", node.span)
        if isinstance(node, ast.Not):
            return -self.trace(node.operand)
        if isinstance(node, (ast.And, ast.Or)):
            reduce = np.minimum if isinstance(node, ast.And) else np.maximum
            out = self.trace(node.operands[0])
            for op in node.operands[1:]:
                out = reduce(out, self.trace(op))
            return out
        if isinstance(node, ast.Implies):
            return np.maximum(-self.trace(node.left), self.trace(node.right))
        if isinstance(node, ast.Iff):
            x, y = self.trace(node.left), self.trace(node.right)
            return np.minimum(np.maximum(-x, y), np.maximum(x, -y))
        if isinstance(node, ast.UNARY_TEMPORAL):
            inner = self.trace(node.operand)
            steps = self.steps(node.interval)
            future = isinstance(node, (ast.Eventually, ast.Always))
            monoid = MAX if isinstance(node, (ast.Eventually, ast.Once)) else MIN
            return self.window(inner, steps, future, monoid)
        if isinstance(node, ast.BINARY_TEMPORAL):
            a, b = self.trace(node.left), self.trace(node.right)
            steps = self.steps(node.interval)
            if isinstance(node, ast.Until):
                return self.until(a, b, steps, future=True)
            if isinstance(node, ast.Since):
                return self.until(a, b, steps, future=False)
            return -self.until(-a, -b, steps, future=True)
        raise TypeError(f"not a formula node: {node!r}")

    def window(self, x: np.ndarray, steps: Steps, future: bool, monoid: Monoid) -> np.ndarray:
        reduce = future_window if future else past_window
        return reduce((x,), steps.lo, steps.hi, monoid)[0]

    def until(self, phi: np.ndarray, psi: np.ndarray, steps: Steps, future: bool) -> np.ndarray:
        """phi U psi (future) or phi S psi (past): a chain of clamps applied to -inf.

        rho(t) = min(min of phi over the first ``lo`` samples, V(t +- lo)), V(s) composing
        the steps x -> min(phi_i, max(psi_i, x)) over the window.
        """
        reduce = future_window if future else past_window
        value = reduce(clamp_elements(phi, psi), steps.lo, steps.hi, CLAMP)[0]
        if steps.lo > 0:
            head = self.window(phi, Steps(0, steps.lo - 1), future, MIN)
            joined = np.minimum(head, value)
            # future windows are never empty; a past one is before sample lo, and there the
            # chain's -inf stands even where the head holds NaN
            value = joined if future else np.where(np.arange(self.n) >= steps.lo, joined, value)
        return value

    def expression(self, node: ast.Expr) -> np.ndarray:
        """The value of an arithmetic expression at every sample (or a scalar)."""
        if isinstance(node, ast.Number):
            return np.float64(node.value)
        if isinstance(node, ast.Name):
            if node.name not in self.index:
                known = ", ".join(self.index) or "none"
                raise self._located(
                    f"unknown signal '{node.name}'{did_you_mean(node.name, list(self.index))}; "
                    f"known signals: {known}",
                    node.span,
                )
            return self.table[:, self.index[node.name]]
        if isinstance(node, ast.Negate):
            return -self.expression(node.operand)
        if isinstance(node, ast.BinaryOp):
            return _BINARY[node.op](self.expression(node.left), self.expression(node.right))
        if isinstance(node, ast.Call):
            args = [self.expression(a) for a in node.args]
            if node.function in _UNARY:
                (arg,) = args
                return _UNARY[node.function](arg)
            if node.function not in ("min", "max", "norm"):
                raise SpecError(f"unknown function '{node.function}'")
            stacked = np.stack([np.broadcast_to(a, (self.n,)) for a in args], axis=-1)
            if node.function == "min":
                return np.min(stacked, axis=-1)
            if node.function == "max":
                return np.max(stacked, axis=-1)
            return np.sqrt(np.sum(stacked * stacked, axis=-1))
        raise TypeError(f"not an expression node: {node!r}")


# ----------------------------------------------------------------------------- entry points


@dataclass(frozen=True)
class Evaluation:
    """Exact robustness of a formula on one trace, and of each of its top-level parts."""

    formula: ast.Formula
    trace: np.ndarray  #: robustness at every sample, shape (N,), float64
    parts: tuple[tuple[ast.Formula, float], ...]  #: (sub-formula, robustness at t = 0)

    @property
    def value(self) -> float:
        """The robustness at t = 0."""
        return float(self.trace[0])


def _evaluator(
    formula: ast.Formula,
    signals: Mapping[str, object],
    dt: float,
    text: str | None,
    source: str | None,
) -> _Evaluator:
    names = signal_names(formula)
    table = stack_signals(signals, names)
    return _Evaluator(table, {n: i for i, n in enumerate(names)}, float(dt), text, source)


def evaluate(
    formula: ast.Formula,
    signals: Mapping[str, object],
    dt: float,
    *,
    text: str | None = None,
    source: str | None = None,
) -> Evaluation:
    """Exact robustness of ``formula`` at every sample, plus its top-level sub-formulas at t = 0.

    ``signals`` maps names to 1-D arrays sampled every ``dt`` seconds; ``text`` and ``source``
    locate errors (an interval bound that is not a multiple of dt) in the spec.
    """
    ev = _evaluator(formula, signals, dt, text, source)
    with np.errstate(all="ignore"):
        trace = np.array(ev.trace(formula), dtype=np.float64)
        parts = tuple((child, float(ev.trace(child)[0])) for child in ast.children(formula))
    return Evaluation(formula, trace, parts)


def robustness_trace(
    formula: ast.Formula,
    signals: Mapping[str, object],
    dt: float,
    *,
    text: str | None = None,
    source: str | None = None,
) -> np.ndarray:
    """Exact robustness of ``formula`` at every sample, as a float64 array of shape (N,)."""
    ev = _evaluator(formula, signals, dt, text, source)
    with np.errstate(all="ignore"):
        return np.array(ev.trace(formula), dtype=np.float64)
