"""Where a NaN robustness comes from: the deepest sub-formula or expression that makes it.

A NaN robustness is neither satisfied nor violated: it is a numerical failure (exit 3), and
the user needs to know which predicate produced it (``log`` of a negative signal, ``inf - inf``
after an overflow) and at which time step. :func:`find_nan` evaluates every sub-formula and
sub-expression with the exact NumPy evaluator and walks down from the root through children
that hold a NaN, to the first node whose own operands are NaN-free: there the NaN arose.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import NumericalError, SpecError
from . import ast
from .numpy_eval import _Evaluator
from .printer import format_expression, format_formula

#: A node of either kind.
Node = ast.Formula | ast.Expr


@dataclass(frozen=True)
class NanSource:
    """The node where a NaN first arises, the first sample where it is NaN, and that time."""

    node: Node
    step: int
    time: float
    #: the signal definition the node belongs to, when the NaN arose inside a mission signal
    signal: str | None = None

    def describe(self) -> str:
        """A sentence naming the node, its kind and the time step."""
        if isinstance(self.node, ast.EXPRESSION_TYPES):
            text, kind = format_expression(self.node), "expression"
        else:
            text, kind = format_formula(self.node), "sub-formula"
        if isinstance(self.node, ast.Name):
            kind = "signal"
        inside = f" (in the definition of signal '{self.signal}')" if self.signal else ""
        return (f"the {kind} '{_clip(text)}'{inside} is NaN at step {self.step} "
                f"(t = {self.time:g} s)")

    @property
    def span(self) -> ast.Span | None:
        """Where the node is in its source text (None for nodes built without one)."""
        return getattr(self.node, "span", None)


def find_nan(
    formula: ast.Formula,
    table: np.ndarray,
    names: Sequence[str],
    dt: float,
    *,
    definitions: Mapping[str, ast.Expr] | None = None,
) -> NanSource | None:
    """The source of a NaN in ``formula``'s robustness on one trace, or None if there is none.

    ``table`` is the (N, len(names)) array of signals sampled every ``dt`` seconds;
    ``definitions`` maps derived signals (a mission's ``signals:``) to their expressions over
    the other columns, so that a NaN in a derived signal is traced into its definition.
    """
    table = np.asarray(table, dtype=np.float64)
    ev = _Evaluator(table, {n: i for i, n in enumerate(names)}, float(dt), None, None)
    with np.errstate(all="ignore"):
        node: Node = formula
        if not np.isnan(ev.trace(formula)).any():
            return None
        while True:
            nan_child = next((c for c in _children(node) if _has_nan(ev, c)), None)
            if nan_child is None:
                break
            node = nan_child
        signal = None
        if isinstance(node, ast.Name) and definitions and node.name in definitions:
            signal = node.name
            inner = find_nan_in_expression(definitions[node.name], ev)
            node = inner if inner is not None else node
        step = int(np.flatnonzero(np.isnan(_values(ev, node)))[0])
    return NanSource(node, step, step * float(dt), signal)


def nan_error(
    formula: ast.Formula,
    table: np.ndarray,
    names: Sequence[str],
    dt: float,
    *,
    what: str = "the robustness",
    text: str | None = None,
    source: str | None = None,
    definitions: Mapping[str, ast.Expr] | None = None,
) -> NumericalError:
    """The NumericalError to raise for a NaN ``what``, naming (and, with ``text``, locating)
    the sub-formula and time step where the NaN arose."""
    found = find_nan(formula, table, names, dt, definitions=definitions)
    if found is None:
        return NumericalError(f"{what} is NaN (a numerical failure, no verdict)")
    message = (f"{what} is NaN (a numerical failure, no verdict): {found.describe()}; check "
               "the signal values there (log or sqrt of a negative number, 0/0, inf - inf "
               "after an overflow)")
    span = found.span if found.signal is None else None
    if span is not None and text is not None:
        located = SpecError(message, text=text, line=span.line, column=span.column,
                            source=source)
        return NumericalError(str(located))
    prefix = f"{source}: " if source else ""
    return NumericalError(prefix + message)


def find_nan_in_expression(expr: ast.Expr, ev: _Evaluator) -> ast.Expr | None:
    """The deepest sub-expression of ``expr`` that is NaN while its operands are not."""
    if not _has_nan(ev, expr):
        return None
    node: Node = expr
    while True:
        nan_child = next((c for c in _children(node) if _has_nan(ev, c)), None)
        if nan_child is None:
            return node  # type: ignore[return-value]
        node = nan_child


def _children(node: Node) -> tuple[Node, ...]:
    if isinstance(node, ast.Predicate):
        return (node.left, node.right)
    if isinstance(node, ast.Negate):
        return (node.operand,)
    if isinstance(node, ast.BinaryOp):
        return (node.left, node.right)
    if isinstance(node, ast.Call):
        return node.args
    if isinstance(node, ast.EXPRESSION_TYPES):
        return ()
    return ast.children(node)


def _values(ev: _Evaluator, node: Node) -> np.ndarray:
    if isinstance(node, ast.EXPRESSION_TYPES):
        return np.broadcast_to(np.asarray(ev.expression(node), dtype=np.float64), (ev.n,))
    return ev.trace(node)


def _has_nan(ev: _Evaluator, node: Node) -> bool:
    return bool(np.isnan(_values(ev, node)).any())


def _clip(text: str, limit: int = 120) -> str:
    return text if len(text) <= limit else text[:limit] + "..."
