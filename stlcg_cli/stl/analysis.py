"""Static facts about formulas: signals used, time horizons, steps, smoothing error bounds."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import SpecError
from . import ast


def expression_names(node: ast.Expr) -> list[str]:
    """Signal names an expression reads, in order of first appearance."""
    if isinstance(node, ast.Name):
        return [node.name]
    if isinstance(node, ast.Negate):
        return expression_names(node.operand)
    if isinstance(node, ast.BinaryOp):
        return _unique(expression_names(node.left) + expression_names(node.right))
    if isinstance(node, ast.Call):
        return _unique([n for a in node.args for n in expression_names(a)])
    return []


def signal_names(node: ast.Formula) -> list[str]:
    """Signal names a formula reads, in order of first appearance."""
    if isinstance(node, ast.Predicate):
        return _unique(expression_names(node.left) + expression_names(node.right))
    return _unique([n for child in ast.children(node) for n in signal_names(child)])


def _unique(names: list[str]) -> list[str]:
    return list(dict.fromkeys(names))


def future_horizon(node: ast.Formula) -> float:
    """How far into the future (seconds) the robustness at t reads; inf if unbounded."""
    if isinstance(node, (ast.Eventually, ast.Always)):
        return node.interval.hi + future_horizon(node.operand)
    if isinstance(node, (ast.Until, ast.Release)):
        return node.interval.hi + max(future_horizon(node.left), future_horizon(node.right))
    if isinstance(node, (ast.Once, ast.Historically)):
        return future_horizon(node.operand)
    if isinstance(node, ast.Since):
        return max(future_horizon(node.left), future_horizon(node.right))
    return max((future_horizon(c) for c in ast.children(node)), default=0.0)


def past_horizon(node: ast.Formula) -> float:
    """How far into the past (seconds) the robustness at t reads; inf if unbounded."""
    if isinstance(node, (ast.Once, ast.Historically)):
        return node.interval.hi + past_horizon(node.operand)
    if isinstance(node, ast.Since):
        return node.interval.hi + max(past_horizon(node.left), past_horizon(node.right))
    return max((past_horizon(c) for c in ast.children(node)), default=0.0)


@dataclass(frozen=True)
class Steps:
    """An interval converted to sample counts; ``hi`` is None for an unbounded interval."""

    lo: int
    hi: int | None


def interval_steps(interval: ast.Interval, dt: float, *, text: str | None = None) -> Steps:
    """Convert an interval in seconds to steps of ``dt``; bounds must be multiples of dt."""
    if not (dt > 0 and math.isfinite(dt)):
        raise SpecError(f"the sample time dt must be a positive number, got {dt!r}")

    def to_steps(value: float, which: str) -> int:
        ratio = value / dt
        if not math.isfinite(ratio):  # a subnormal dt: 2 / 1e-320 overflows
            span = interval.span
            raise SpecError(
                f"the interval's {which} bound {value:g} s is too many steps of the sample "
                f"time dt = {dt:g} s to count",
                text=text,
                line=span.line if span else None,
                column=span.column if span else None,
            )
        steps = round(ratio)
        if abs(ratio - steps) > 1e-9 * max(1.0, abs(ratio)):
            span = interval.span
            raise SpecError(
                f"the interval's {which} bound {value:g} s is not a multiple of the sample "
                f"time dt = {dt:g} s ({ratio:.6g} steps)",
                text=text,
                line=span.line if span else None,
                column=span.column if span else None,
            )
        return int(steps)

    lo = to_steps(interval.lo, "lower")
    hi = None if math.isinf(interval.hi) else to_steps(interval.hi, "upper")
    return Steps(lo, hi)


def smoothing_error_bound(
    node: ast.Formula, n_samples: int, dt: float, smoothing: float
) -> float:
    """A bound on |smooth - exact| robustness, valid at every time step.

    Each soft reduction over n terms is within log(n)/k of the exact max or min, and every
    operator is 1-Lipschitz in the sup norm of its operands, so errors add along the deepest
    path: bound(node) = own(node) + max over children of bound(child). Until, release and
    since are computed as a chain of m soft clamps x -> smin(phi_i, smax(psi_i, x)) (one per
    sample of the window, m <= b + 2 with b the upper bound in steps); such a chain stays within
    log(m + 1)/k of the exact value however long it is (proof in the README), so the error
    does not grow step by step with the trace length.
    """
    k = float(smoothing)
    n = max(int(n_samples), 1)

    def window(steps: Steps) -> int:
        hi = n - 1 if steps.hi is None else min(steps.hi, n - 1 + steps.lo)
        return max(1, min(hi - steps.lo + 1, n))

    def bound(f: ast.Formula) -> float:
        kids = max((bound(c) for c in ast.children(f)), default=0.0)
        if isinstance(f, (ast.And, ast.Or)):
            return kids + math.log(len(f.operands)) / k
        if isinstance(f, ast.Implies):
            return kids + math.log(2) / k
        if isinstance(f, ast.Iff):
            return kids + 2 * math.log(2) / k
        if isinstance(f, ast.UNARY_TEMPORAL):
            return kids + math.log(window(interval_steps(f.interval, dt))) / k
        if isinstance(f, ast.BINARY_TEMPORAL):
            steps = interval_steps(f.interval, dt)
            chain = n + 1 if steps.hi is None else min(steps.hi + 1, n) + 1
            return kids + math.log(chain + 1) / k
        return kids

    return bound(node)
