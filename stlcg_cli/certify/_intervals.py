"""Interval evaluation of a formula tree: bounds on every predicate give bounds on rho.

Exact robustness is built from max, min and negation of predicate values, and every STL
operator is monotone non-decreasing in each operand (negation is decreasing). So if every
predicate trace lies between a lower and an upper trace, evaluating the tree on the lower
traces (swapped under each negation) gives a lower bound on the robustness trace, and on the
upper traces an upper bound. The temporal operators are the compiler's own exact reductions
(``stl.compile.exact_operators``: windows and the until clamp chain), applied to each bound trace.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import jax
import jax.numpy as jnp

from ..errors import SpecError
from ..problem import Pair
from ..stl import ast
from ..stl.compile import exact_operators

#: (P_lo, P_hi), each (n_predicates, N), to the (lo, hi) robustness traces, each (N,).
BoundsFn = Callable[[jax.Array, jax.Array], Pair]


def collect_predicates(formulas: Sequence[ast.Formula]) -> list[ast.Predicate]:
    """The distinct predicates of some formulas, in order of first appearance."""
    seen: dict[ast.Predicate, None] = {}

    def walk(node: ast.Formula) -> None:
        if isinstance(node, ast.Predicate):
            seen.setdefault(node, None)
        for child in ast.children(node):
            walk(child)

    for formula in formulas:
        walk(formula)
    return list(seen)


def formula_bounds(
    formula: ast.Formula,
    predicates: Sequence[ast.Predicate],
    dt: float,
    *,
    text: str | None = None,
    source: str | None = None,
) -> BoundsFn:
    """A function from predicate bound tables to the formula's (lo, hi) robustness traces.

    Row i of the tables bounds ``predicates[i]``'s margin (e1 - e2 for >=, e2 - e1 for <=).
    """
    index = {p: i for i, p in enumerate(predicates)}
    comp = exact_operators(dt, text=text, source=source)

    def monotone(fn: Callable[..., jax.Array], parts: Sequence[BoundsFn]) -> BoundsFn:
        def out(P_lo: jax.Array, P_hi: jax.Array) -> Pair:
            bounds = [p(P_lo, P_hi) for p in parts]
            return fn(*(b[0] for b in bounds)), fn(*(b[1] for b in bounds))

        return out

    def build(node: ast.Formula) -> BoundsFn:
        if isinstance(node, ast.Constant):
            value = math.inf if node.value else -math.inf

            def constant(P_lo: jax.Array, P_hi: jax.Array) -> Pair:
                full = jnp.full(P_lo.shape[-1:], value, P_lo.dtype)
                return full, full

            return constant
        if isinstance(node, ast.Predicate):
            row = index[node]
            return lambda P_lo, P_hi: (P_lo[row], P_hi[row])
        if isinstance(node, ast.FormulaRef):
            raise SpecError(f"unresolved formula reference '{node.name}'", source=source)
        if isinstance(node, ast.Not):
            inner = build(node.operand)

            def negate(P_lo: jax.Array, P_hi: jax.Array) -> Pair:
                lo, hi = inner(P_lo, P_hi)
                return -hi, -lo

            return negate
        if isinstance(node, (ast.And, ast.Or)):
            parts = [build(op) for op in node.operands]
            reduce = comp.minimum if isinstance(node, ast.And) else comp.maximum
            return monotone(lambda *xs: reduce(list(xs)), parts)
        if isinstance(node, ast.Implies):
            return build(ast.Or((ast.Not(node.left), node.right)))
        if isinstance(node, ast.Iff):
            a, b = node.left, node.right
            return build(ast.And((ast.Or((ast.Not(a), b)), ast.Or((a, ast.Not(b))))))
        if isinstance(node, ast.UNARY_TEMPORAL):
            steps = comp.steps(node.interval)
            future = isinstance(node, (ast.Eventually, ast.Always))
            sign = 1.0 if isinstance(node, (ast.Eventually, ast.Once)) else -1.0
            return monotone(
                lambda x: sign * comp.window(sign * x, steps, future), [build(node.operand)]
            )
        if isinstance(node, ast.BINARY_TEMPORAL):
            steps = comp.steps(node.interval)
            parts = [build(node.left), build(node.right)]
            if isinstance(node, ast.Release):
                return monotone(lambda a, b: -comp.until(-a, -b, steps, True), parts)
            future = isinstance(node, ast.Until)
            return monotone(lambda a, b: comp.until(a, b, steps, future), parts)
        raise TypeError(f"not a formula node: {node!r}")

    return build(formula)
