"""Render formulas and expressions back to normalised surface syntax.

The output re-parses to an equal formula: ``parse_formula(format_formula(phi)) == phi``.
"""

from __future__ import annotations

import math

from . import ast

# Binding strength, loosest first; larger numbers bind tighter.
_IFF, _IMPLIES, _OR, _AND, _BINARY, _UNARY, _PREDICATE = 1, 2, 3, 4, 5, 6, 7
_SUM, _PRODUCT, _NEG, _POW, _ATOM = 8, 9, 10, 11, 12

_UNARY_KEYWORDS = {ast.Eventually: "F", ast.Always: "G", ast.Once: "O", ast.Historically: "H"}
_BINARY_KEYWORDS = {ast.Until: "U", ast.Release: "R", ast.Since: "S"}


def format_number(value: float) -> str:
    """Shortest text that reads back as the same float (``2`` for 2.0, ``inf`` for infinity)."""
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text


def format_interval(interval: ast.Interval) -> str:
    """``[lo, hi]`` in seconds, or '' for the default [0, inf]."""
    if interval.is_default:
        return ""
    return f"[{format_number(interval.lo)}, {format_number(interval.hi)}]"


def format_formula(node: ast.Formula) -> str:
    """Normalised text of a formula, with only the parentheses precedence requires."""
    return _formula(node)[0]


def format_expression(node: ast.Expr) -> str:
    """Normalised text of an arithmetic expression."""
    return _expr(node)[0]


def _wrap(text_prec: tuple[str, int], needed: int) -> str:
    text, prec = text_prec
    return f"({text})" if prec < needed else text


def _formula(node: ast.Formula) -> tuple[str, int]:
    if isinstance(node, ast.Constant):
        return ("true" if node.value else "false"), _ATOM
    if isinstance(node, ast.FormulaRef):
        return node.name, _ATOM
    if isinstance(node, ast.Predicate):
        return f"{_wrap(_expr(node.left), _SUM)} {node.rel} {_wrap(_expr(node.right), _SUM)}", \
            _PREDICATE
    if isinstance(node, ast.Not):
        return f"not {_wrap(_formula(node.operand), _UNARY)}", _UNARY
    if isinstance(node, (ast.And, ast.Or)):
        word, prec = ("and", _AND) if isinstance(node, ast.And) else ("or", _OR)
        parts = [_wrap(_formula(op), prec + 1) for op in node.operands]
        return f" {word} ".join(parts), prec
    if isinstance(node, ast.Implies):
        left = _wrap(_formula(node.left), _IMPLIES + 1)
        right = _wrap(_formula(node.right), _IMPLIES)
        return f"{left} implies {right}", _IMPLIES
    if isinstance(node, ast.Iff):
        left = _wrap(_formula(node.left), _IFF)
        right = _wrap(_formula(node.right), _IFF + 1)
        return f"{left} iff {right}", _IFF
    if isinstance(node, ast.UNARY_TEMPORAL):
        keyword = _UNARY_KEYWORDS[type(node)] + format_interval(node.interval)
        return f"{keyword} {_wrap(_formula(node.operand), _UNARY)}", _UNARY
    if isinstance(node, ast.BINARY_TEMPORAL):
        keyword = _BINARY_KEYWORDS[type(node)] + format_interval(node.interval)
        left = _wrap(_formula(node.left), _BINARY + 1)
        right = _wrap(_formula(node.right), _BINARY)
        return f"{left} {keyword} {right}", _BINARY
    raise TypeError(f"not a formula node: {node!r}")


def _expr(node: ast.Expr) -> tuple[str, int]:
    if isinstance(node, ast.Number):
        return format_number(node.value), (_NEG if node.value < 0 else _ATOM)
    if isinstance(node, ast.Name):
        return node.name, _ATOM
    if isinstance(node, ast.Call):
        return f"{node.function}({', '.join(_expr(a)[0] for a in node.args)})", _ATOM
    if isinstance(node, ast.Negate):
        return f"-{_wrap(_expr(node.operand), _NEG)}", _NEG
    if isinstance(node, ast.BinaryOp):
        if node.op in "+-":
            prec = _SUM
        elif node.op in "*/":
            prec = _PRODUCT
        else:
            left = _wrap(_expr(node.left), _ATOM)
            return f"{left}^{_wrap(_expr(node.right), _NEG)}", _POW
        left = _wrap(_expr(node.left), prec)
        right = _wrap(_expr(node.right), prec + 1)
        return f"{left} {node.op} {right}", prec
    raise TypeError(f"not an expression node: {node!r}")
