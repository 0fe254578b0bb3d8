"""Find the simple regions a spec talks about: discs/spheres |p - c| <= r or >= r."""

from __future__ import annotations

from dataclasses import dataclass

from ..stl import ast


@dataclass(frozen=True)
class Sphere:
    """A region boundary |(p_1 - c_1, ..., p_d - c_d)| = radius over position states."""

    states: tuple[str, ...]
    centre: tuple[float, ...]
    radius: float


def _norm_centre(
    expr: ast.Expr, positions: set[str]
) -> tuple[tuple[str, ...], tuple[float, ...]] | None:
    if not (isinstance(expr, ast.Call) and expr.function == "norm"):
        return None
    states, centre = [], []
    for arg in expr.args:
        if isinstance(arg, ast.Name) and arg.name in positions:
            states.append(arg.name)
            centre.append(0.0)
        elif (isinstance(arg, ast.BinaryOp) and arg.op in "+-" and isinstance(arg.left, ast.Name)
              and arg.left.name in positions and isinstance(arg.right, ast.Number)):
            states.append(arg.left.name)
            centre.append(arg.right.value if arg.op == "-" else -arg.right.value)
        else:
            return None
    return tuple(states), tuple(centre)


def spheres(spec: ast.Formula, signals: dict[str, ast.Expr], positions: set[str]) -> list[Sphere]:
    """Every `norm(...) REL constant` (directly or through a named signal) in the spec."""
    found: list[Sphere] = []

    def resolve(expr: ast.Expr) -> ast.Expr:
        if isinstance(expr, ast.Name) and expr.name in signals:
            return signals[expr.name]
        return expr

    def visit(node: ast.Formula) -> None:
        if isinstance(node, ast.Predicate):
            for side, other in ((node.left, node.right), (node.right, node.left)):
                hit = _norm_centre(resolve(side), positions)
                if hit is not None and isinstance(other, ast.Number) and other.value > 0:
                    sphere = Sphere(hit[0], hit[1], other.value)
                    if sphere not in found:
                        found.append(sphere)
        for child in ast.children(node):
            visit(child)

    visit(spec)
    return found
