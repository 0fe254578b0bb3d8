"""Compile arithmetic expressions of the spec language to JAX functions of a signal table."""

from __future__ import annotations

from collections.abc import Callable, Mapping

import jax
import jax.numpy as jnp

from ..errors import SpecError, did_you_mean
from . import ast

#: A compiled expression: from an (N, n_signals) array to an (N,) array or a scalar.
ExprFn = Callable[[jax.Array], jax.Array]


@jax.custom_jvp
def safe_norm(x: jax.Array) -> jax.Array:
    """Euclidean norm over the last axis whose gradient at the origin is 0 instead of NaN."""
    return jnp.sqrt(jnp.sum(x * x, axis=-1))


@safe_norm.defjvp
def _safe_norm_jvp(
    primals: tuple[jax.Array], tangents: tuple[jax.Array]
) -> tuple[jax.Array, jax.Array]:
    (x,), (tx,) = primals, tangents
    norm = safe_norm(x)
    positive = norm > 0
    denom = jnp.where(positive, norm, 1.0)
    return norm, jnp.where(positive, jnp.sum(x * tx, axis=-1) / denom, 0.0)


_UNARY: dict[str, Callable[[jax.Array], jax.Array]] = {
    "abs": jnp.abs,
    "sqrt": jnp.sqrt,
    "exp": jnp.exp,
    "log": jnp.log,
    "sin": jnp.sin,
    "cos": jnp.cos,
}

_BINARY: dict[str, Callable[[jax.Array, jax.Array], jax.Array]] = {
    "+": jnp.add,
    "-": jnp.subtract,
    "*": jnp.multiply,
    "/": jnp.divide,
    "^": jnp.power,
}


def compile_expression(
    node: ast.Expr,
    index: Mapping[str, int],
    *,
    text: str | None = None,
    source: str | None = None,
) -> ExprFn:
    """A function of the (N, n_signals) signal table computing ``node`` at every sample.

    ``index`` maps signal names to columns; an unknown name is a located SpecError.
    """
    if isinstance(node, ast.Number):
        value = node.value
        return lambda X: jnp.asarray(value, X.dtype)
    if isinstance(node, ast.Name):
        if node.name not in index:
            known = ", ".join(index) or "none"
            span = node.span
            raise SpecError(
                f"unknown signal '{node.name}'{did_you_mean(node.name, list(index))}; "
                f"known signals: {known}",
                text=text,
                line=span.line if span else None,
                column=span.column if span else None,
                source=source,
            )
        col = index[node.name]
        return lambda X: X[..., col]
    if isinstance(node, ast.Negate):
        inner = compile_expression(node.operand, index, text=text, source=source)
        return lambda X: -inner(X)
    if isinstance(node, ast.BinaryOp):
        left = compile_expression(node.left, index, text=text, source=source)
        right = compile_expression(node.right, index, text=text, source=source)
        op = _BINARY[node.op]
        return lambda X: op(left(X), right(X))
    if isinstance(node, ast.Call):
        args = [compile_expression(a, index, text=text, source=source) for a in node.args]
        return _call(node.function, args)
    raise TypeError(f"not an expression node: {node!r}")


def _call(function: str, args: list[ExprFn]) -> ExprFn:
    if function in _UNARY:
        fn, (arg,) = _UNARY[function], args
        return lambda X: fn(arg(X))

    def stacked(X: jax.Array) -> jax.Array:
        n = X.shape[:-1]
        return jnp.stack([jnp.broadcast_to(a(X), n).astype(X.dtype) for a in args], axis=-1)

    if function == "min":
        return lambda X: jnp.min(stacked(X), axis=-1)
    if function == "max":
        return lambda X: jnp.max(stacked(X), axis=-1)
    if function == "norm":
        return lambda X: safe_norm(stacked(X))
    raise SpecError(f"unknown function '{function}'")
