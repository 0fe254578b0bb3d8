"""Predicates of the MILP encoding: a margin's affine part plus bounded nonlinear atoms.

Predicates must be affine in the signals, plus norm / abs / max / min of piecewise-affine
arguments (nested: max and min of anything encodable, norms of affine arguments or of
non-affine ones whose sign interval bounds fix, as the signed distances of regions need).
Each atom is replaced by a variable below or above it (``ValueEncoder``'s polygons and max
rows), in the direction that keeps the margin's encoded value a lower bound: an
over-estimate of a norm where it is subtracted (``norm(p) <= c``: linear rows), an
under-estimate where it is added (``norm(p) >= c``: binaries). Anything else is refused with a
located ``NotEncodableError``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from ..errors import SpecError
from ..stl import ast
from ._milp import LinExpr
from ._values import Bounded, Value, ValueEncoder


class NotEncodableError(SpecError):
    """A predicate or expression the MILP cannot encode."""


class PredicateEncoder:
    """Encodes predicates over one trace: ``columns[name][k]`` is each table column at step k,
    ``signals`` the declared signals' expressions (substituted where they are read)."""

    def __init__(
        self,
        values: ValueEncoder,
        columns: Mapping[str, Sequence[Bounded | float]],
        signals: Mapping[str, ast.Expr],
        *,
        text: str | None = None,
        source: str | None = None,
        margins: Mapping[str, Sequence[float]] | None = None,
    ) -> None:
        """``margins[name][k]``: how far the exogenous box can move column ``name`` at step k
        (either way). Given, every affine term is encoded at its worst case over the box,
        a lower bound for every chi in it (the triangle inequality across columns), and
        norms are refused: a sound robust encoding of piecewise-affine predicates."""
        self.values = values
        self.columns = columns
        self.signals = signals
        self.text = text
        self.source = source
        self.margins = {k: v for k, v in (margins or {}).items() if any(x > 0 for x in v)}
        self._atoms: dict[tuple[object, ...], Bounded] = {}

    def _spread(self, name: str, k: int) -> float:
        """How far the exogenous box moves column ``name`` at step k (0 without margins)."""
        row = self.margins.get(name)
        return 0.0 if row is None else float(row[k])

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
        return (self.values.bounded(total),)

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
            worst = -abs(scale) * self._spread(expr.name, k)  # the box's worst case
            if isinstance(cell, float):
                return LinExpr(const=scale * cell + worst), []
            return cell.expr * scale + worst, []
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
            if self.margins and expr.function in ("norm", "abs"):
                raise self.refuse(where, f"{expr.function}() under an uncertain box (the "
                                  "robust encoding takes piecewise-affine predicates)")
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
            if self._spread(expr.name, k) > 0:  # the box moves it: not a constant
                return None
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
                functions: dict[str, Callable[[np.ndarray], float]] = {
                    "abs": lambda v: abs(v[0]),
                    "sqrt": lambda v: np.sqrt(v[0]),
                    "exp": lambda v: np.exp(v[0]),
                    "log": lambda v: np.log(v[0]),
                    "sin": lambda v: np.sin(v[0]),
                    "cos": lambda v: np.cos(v[0]),
                    "min": np.min,
                    "max": np.max,
                    "norm": lambda v: np.sqrt(np.sum(v * v)),
                }
                return float(functions[expr.function](vals))
        raise TypeError(f"not an expression node: {expr!r}")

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
            out = self.values.norm_lower(args) if lower else self.values.norm_upper(args)
        elif f == "max":
            args = [self.expr_bound(a, k, lower=lower, node=node) for a in atom.args]
            out = self.values.max_lower(args) if lower else self.values.max_upper(args)
        else:  # min(a) = -max(-a)
            args = [self.expr_bound(a, k, lower=lower, node=node) for a in atom.args]
            neg = [Bounded(-b.expr, -b.hi, -b.lo) for b in args]
            inner = self.values.max_upper(neg) if lower else self.values.max_lower(neg)
            out = Bounded(-inner.expr, -inner.hi, -inner.lo)
        self._atoms[key] = out
        return out

    def expr_bound(self, expr: ast.Expr, k: int, *, lower: bool, node: ast.Predicate) -> Bounded:
        """An expression at or below (``lower``) / at or above its value at step k."""
        scale = 1.0 if lower else -1.0
        total, atoms = self.linearize(expr, scale, k, node)  # scale * expr
        for coef, atom in atoms:
            total = total + self.atom_bound(atom, k, lower=coef > 0, node=node).expr * coef
        return self.values.bounded(total if lower else -total)

    def magnitude_bound(
        self, expr: ast.Expr, k: int, *, lower: bool, node: ast.Predicate, function: str
    ) -> Bounded:
        """For a norm: the argument itself if affine, else a bound on |argument| of fixed sign
        (a lower bound that is >= 0, or an upper bound)."""
        affine, atoms = self.linearize(expr, 1.0, k, node)
        if not atoms:
            return self.values.bounded(affine)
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
            bound = self.values.max_lower([bound, Bounded(LinExpr(), 0.0, 0.0)])
        return bound

    def interval(self, expr: ast.Expr, k: int, node: ast.Predicate) -> tuple[float, float]:
        """Sound [lo, hi] of an expression at step k over the variable box (no new rows)."""
        constant = self.constant(expr, k)
        if constant is not None:
            return constant, constant
        affine, atoms = self.linearize(expr, 1.0, k, node)
        lo, hi = (affine.const, affine.const) if affine.is_constant else self.values.bounds(affine)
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
