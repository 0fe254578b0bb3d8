"""Operands of a conjunction that differ only in their signals and constants, as one template.

A fleet's spec repeats one formula per agent or per pair of agents (``forall a, b in robots:
G dist(a, b) >= 0.5`` is one ``G norm(...) >= 0.5`` per pair). Compiled one by one, the
program (and XLA's compile time) grows with the number of copies. ``templates`` finds the
operands of an ``and`` / ``or`` that are the same formula up to which signals they read and
the values of their numbers; each such set is compiled once, with the signals and numbers as
the columns of a small table, and ``vmap``-ed over the copies.

A template's key is the formula with every signal replaced by the index of its first
appearance (so ``a - b`` and ``a - a`` differ) and every number by a slot, except exponents of
``^``, which stay part of the key. Intervals, comparisons and functions are part of the key.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from dataclasses import dataclass

from . import ast

#: Column names of a template's table: signals, then numbers.
SIGNAL_SLOT = "\0s{}"
NUMBER_SLOT = "\0n{}"


@dataclass(frozen=True)
class Copy:
    """One operand as an instance of its template: the signals it reads (slot order) and the
    values of its numbers (slot order)."""

    names: tuple[ast.Name, ...]
    numbers: tuple[float, ...]


@dataclass
class Template:
    """A formula with slots for signals and numbers, and the operands that instantiate it
    (their positions among the operands and their slot values)."""

    formula: ast.Formula
    positions: list[int]
    copies: list[Copy]


class _Abstractor:
    """Walks one operand, collecting its slot values and building its key and template."""

    def __init__(self) -> None:
        self.names: dict[str, int] = {}
        self.name_nodes: list[ast.Name] = []
        self.numbers: list[float] = []

    def expr(self, node: ast.Expr) -> tuple[Hashable, ast.Expr]:
        if isinstance(node, ast.Name):
            slot = self.names.get(node.name)
            if slot is None:
                slot = self.names[node.name] = len(self.name_nodes)
                self.name_nodes.append(node)
            return ("s", slot), ast.Name(SIGNAL_SLOT.format(slot), node.span)
        if isinstance(node, ast.Number):
            slot = len(self.numbers)
            self.numbers.append(node.value)
            return ("n",), ast.Name(NUMBER_SLOT.format(slot), node.span)
        if isinstance(node, ast.Negate):
            key, operand = self.expr(node.operand)
            return ("neg", key), ast.Negate(operand, node.span)
        if isinstance(node, ast.BinaryOp):
            left_key, left = self.expr(node.left)
            if node.op == "^" and isinstance(node.right, ast.Number):
                right_key: Hashable = ("pow", node.right.value)
                right: ast.Expr = node.right
            else:
                right_key, right = self.expr(node.right)
            return (node.op, left_key, right_key), ast.BinaryOp(node.op, left, right, node.span)
        if isinstance(node, ast.Call):
            parts = [self.expr(a) for a in node.args]
            return ((node.function, *(k for k, _ in parts)),
                    ast.Call(node.function, tuple(a for _, a in parts), node.span))
        raise TypeError(f"not an expression node: {node!r}")

    def formula(self, node: ast.Formula) -> tuple[Hashable, ast.Formula]:
        if isinstance(node, ast.Predicate):
            left_key, lhs = self.expr(node.left)
            right_key, rhs = self.expr(node.right)
            return (("pred", node.rel, left_key, right_key),
                    ast.Predicate(lhs, node.rel, rhs, node.span))
        if isinstance(node, (ast.Constant, ast.FormulaRef)):
            return (type(node).__name__, node), node
        if isinstance(node, ast.Not):
            key, negated = self.formula(node.operand)
            return ("not", key), ast.Not(negated, node.span)
        if isinstance(node, (ast.And, ast.Or)):
            parts = [self.formula(op) for op in node.operands]
            return ((type(node).__name__, *(k for k, _ in parts)),
                    type(node)(tuple(f for _, f in parts), node.span))
        if isinstance(node, ast.UNARY_TEMPORAL):
            key, inner = self.formula(node.operand)
            return ((type(node).__name__, (node.interval.lo, node.interval.hi), key),
                    type(node)(node.interval, inner, node.span))
        if isinstance(node, (*ast.BINARY_TEMPORAL, ast.Implies, ast.Iff)):
            first_key, first = self.formula(node.left)
            second_key, second = self.formula(node.right)
            rebuilt: ast.Formula
            if isinstance(node, ast.BINARY_TEMPORAL):
                interval: tuple[float, float] | None = (node.interval.lo, node.interval.hi)
                rebuilt = type(node)(node.interval, first, second, node.span)
            else:
                interval = None
                rebuilt = type(node)(first, second, node.span)
            return (type(node).__name__, interval, first_key, second_key), rebuilt
        raise TypeError(f"not a formula node: {node!r}")


def templates(operands: Sequence[ast.Formula], least: int = 2) -> list[Template]:
    """The operands grouped by template (first appearance first), groups of at least
    ``least`` copies only; operands in no group are left out."""
    found: dict[Hashable, Template] = {}
    for position, operand in enumerate(operands):
        walker = _Abstractor()
        key, formula = walker.formula(operand)
        copy = Copy(tuple(walker.name_nodes), tuple(walker.numbers))
        if key in found:
            found[key].positions.append(position)
            found[key].copies.append(copy)
        else:
            found[key] = Template(formula, [position], [copy])
    return [t for t in found.values() if len(t.positions) >= least]
