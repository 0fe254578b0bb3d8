"""Warnings for formulas that parse but are unlikely to mean what their author wants."""

from __future__ import annotations

from ..errors import SpecError
from . import ast
from .printer import format_expression


def equality_predicates(node: ast.Formula) -> list[ast.Predicate]:
    """Every ``a == b`` predicate of a formula, in source order."""
    if isinstance(node, ast.Predicate):
        return [node] if node.rel == "==" else []
    return [p for child in ast.children(node) for p in equality_predicates(child)]


def equality_message(pred: ast.Predicate) -> str:
    """Why ``a == b`` is a zero-robustness trap, and what to write instead."""
    left, right = format_expression(pred.left), format_expression(pred.right)
    difference = format_expression(ast.BinaryOp("-", pred.left, pred.right))
    return (
        f"'{left} == {right}' is an exact equality, a zero-robustness trap: its robustness "
        "-|a - b| is never positive, so it is satisfied at best with robustness 0, never "
        f"robustly; write 'abs({difference}) <= eps' with the tolerance eps you accept"
    )


def formula_warnings(
    node: ast.Formula, *, text: str | None = None, source: str | None = None
) -> list[SpecError]:
    """Located warnings (as SpecError values, not raised) for the traps in a formula."""
    out = []
    for pred in equality_predicates(node):
        span = pred.span
        out.append(SpecError(
            equality_message(pred),
            text=text,
            line=span.line if span else None,
            column=span.column if span else None,
            source=source,
        ))
    return out
