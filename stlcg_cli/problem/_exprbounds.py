"""Sound bounds on the expression language over a box of chi, at every time step.

A value is bounded in one of three forms, all (N,)-shaped along time:

* a Python float: a constant (folded at trace time);
* ``Affine(a, G, err)``: the value is a + G z + e for some z in [-1, 1]^d and |e| <= err, where
  z is the box's normalised coordinates (chi = centre + radius * z). Sums, differences and
  constant multiples stay affine and exact; this is what the linear closed loops give;
* an interval pair ``(lo, hi)``: everything else, by the inclusion functions of ``inclusion``.

``norm`` of affine arguments gets dedicated bounds (``affine_norm``): its maximum over the box
by enumerating vertices (a convex function peaks at one) and its minimum from the dual of the
small convex problem min_z ||a + G z||, both exact up to rounding where the box is small enough
to enumerate, sound always.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..stl import ast
from ..stl.analysis import expression_names
from . import _inclusion as iv
from ._inclusion import Pair

#: Box dimensions enumerated exactly for the maximum of a norm (2^8 = 256 vertices); the rest
#: of the dimensions are bounded by the triangle inequality.
VERTEX_DIMS = 8
#: Accelerated projected-gradient steps for the minimiser behind the dual lower bound of a norm.
DUAL_ITERATIONS = 60


class Affine(NamedTuple):
    """a + G z + e with z in [-1, 1]^d and |e| <= err; a and err (N,), G (N, d)."""

    a: jax.Array
    G: jax.Array
    err: jax.Array


Form = float | Affine | Pair


def radius(form: Affine) -> jax.Array:
    """sum_j |G_j|: the half-width of the affine form's exact range."""
    return jnp.sum(jnp.abs(form.G), axis=-1)


def to_pair(form: Form, n: int) -> Pair:
    """The (lo, hi) interval of a form, (n,)-shaped, padded outward."""
    if isinstance(form, Affine):
        rad = radius(form)
        lo, hi = form.a - rad - form.err, form.a + rad + form.err
        return iv.pad(lo, hi, jnp.abs(form.a) + rad)
    if isinstance(form, tuple) and not isinstance(form, Affine):
        lo, hi = form
        return jnp.broadcast_to(lo, (n,)), jnp.broadcast_to(hi, (n,))
    value = jnp.full((n,), float(form))
    return value, value


def _constant(node: ast.Expr) -> float | None:
    """The value of an expression that reads no signal, else None."""
    if expression_names(node):
        return None
    with np.errstate(all="ignore"):
        return float(_evaluate_constant(node))


_NUMPY = {"abs": np.abs, "sqrt": np.sqrt, "exp": np.exp, "log": np.log, "sin": np.sin,
          "cos": np.cos}


def _evaluate_constant(node: ast.Expr) -> np.float64:
    """A signal-free expression evaluated in NumPy float64 (as the compiled one would be)."""
    if isinstance(node, ast.Number):
        return np.float64(node.value)
    if isinstance(node, ast.Negate):
        return -_evaluate_constant(node.operand)
    if isinstance(node, ast.BinaryOp):
        a, b = _evaluate_constant(node.left), _evaluate_constant(node.right)
        ops = {"+": np.add, "-": np.subtract, "*": np.multiply, "/": np.divide,
               "^": np.power}
        return ops[node.op](a, b)
    if isinstance(node, ast.Call):
        args = [_evaluate_constant(a) for a in node.args]
        if node.function in _NUMPY:
            return _NUMPY[node.function](args[0])
        if node.function == "min":
            return np.min(args)
        if node.function == "max":
            return np.max(args)
        return np.sqrt(np.sum(np.square(args)))
    raise TypeError(f"not a constant expression: {node!r}")


class ExpressionBounder:
    """Bounds expressions given bounds on the base columns (states, inputs, t).

    ``leaves`` maps each base column name to its Form; ``signals`` maps declared signal names to
    their expressions over the base columns (substituted where they are read).
    """

    def __init__(self, leaves: Mapping[str, Form], signals: Mapping[str, ast.Expr], n: int):
        self.leaves = dict(leaves)
        self.signals = signals
        self.n = n
        self._memo: dict[str, Form] = {}

    def pair(self, node: ast.Expr) -> Pair:
        return to_pair(self.form(node), self.n)

    def form(self, node: ast.Expr) -> Form:
        const = _constant(node)
        if const is not None:
            return const
        if isinstance(node, ast.Name):
            if node.name in self.leaves:
                return self.leaves[node.name]
            if node.name not in self._memo:
                self._memo[node.name] = self.form(self.signals[node.name])
            return self._memo[node.name]
        if isinstance(node, ast.Negate):
            inner = self.form(node.operand)
            if isinstance(inner, Affine):
                return Affine(-inner.a, -inner.G, inner.err)
            return iv.neg(to_pair(inner, self.n))
        if isinstance(node, ast.BinaryOp):
            return self.binary(node.op, self.form(node.left), self.form(node.right))
        if isinstance(node, ast.Call):
            return self.call(node.function, [self.form(a) for a in node.args])
        raise TypeError(f"not an expression node: {node!r}")

    def binary(self, op: str, left: Form, right: Form) -> Form:
        n = self.n
        if op in ("+", "-"):
            sign = 1.0 if op == "+" else -1.0
            if isinstance(left, Affine) and isinstance(right, (float, Affine)):
                return _affine_sum(left, right, sign)
            if isinstance(left, float) and isinstance(right, Affine):
                neg = right if sign > 0 else Affine(-right.a, -right.G, right.err)
                return _affine_sum(neg, left, 1.0)
            fn = iv.add if op == "+" else iv.sub
            return fn(to_pair(left, n), to_pair(right, n))
        if op == "*":
            if isinstance(left, float) and isinstance(right, Affine):
                return _affine_scale(right, left)
            if isinstance(right, float) and isinstance(left, Affine):
                return _affine_scale(left, right)
            return iv.mul(to_pair(left, n), to_pair(right, n))
        if op == "/":
            if isinstance(right, float) and isinstance(left, Affine) and right != 0.0:
                return _affine_scale(left, 1.0 / right)
            return iv.div(to_pair(left, n), to_pair(right, n))
        if op == "^":
            if isinstance(right, float) and right.is_integer() and abs(right) <= 64:
                return iv.integer_power(to_pair(left, n), int(right))
            return iv.power(to_pair(left, n), to_pair(right, n))
        raise TypeError(f"unknown operator {op!r}")

    def call(self, function: str, args: list[Form]) -> Form:
        n = self.n
        affine = [a for a in args if isinstance(a, (Affine, float))]
        if function == "norm" and len(affine) == len(args) and any(
            isinstance(a, Affine) for a in affine
        ):
            d = next(a for a in affine if isinstance(a, Affine)).G.shape[-1]
            return affine_norm([_as_affine(a, n, d) for a in affine])
        pairs = [to_pair(a, n) for a in args]
        unary = {
            "abs": iv.absolute,
            "sqrt": iv.sqrt,
            "exp": iv.exp,
            "log": iv.log,
            "sin": iv.sin,
            "cos": iv.cos,
        }
        if function in unary:
            return unary[function](pairs[0])
        if function == "min":
            return iv.minimum(*pairs)
        if function == "max":
            return iv.maximum(*pairs)
        if function == "norm":
            return iv.norm(*pairs)
        raise TypeError(f"unknown function {function!r}")


def _as_affine(form: Affine | float, n: int, d: int) -> Affine:
    if isinstance(form, Affine):
        return form
    return Affine(jnp.full((n,), float(form)), jnp.zeros((n, d)), jnp.zeros((n,)))


def _affine_sum(a: Affine, b: Affine | float, sign: float) -> Affine:
    if isinstance(b, float):
        out = a.a + sign * b
        return Affine(out, a.G, a.err + iv.REL * (jnp.abs(a.a) + abs(b)))
    out = a.a + sign * b.a
    rounding = iv.REL * (jnp.abs(a.a) + jnp.abs(b.a) + radius(a) + radius(b))
    return Affine(out, a.G + sign * b.G, a.err + b.err + rounding)


def _affine_scale(a: Affine, c: float) -> Affine:
    out = c * a.a
    return Affine(out, c * a.G, abs(c) * a.err + iv.REL * (jnp.abs(out) + abs(c) * radius(a)))


# ----------------------------------------------------------------------------- norms


def _vertices(d: int) -> np.ndarray:
    return np.array(list(itertools.product((-1.0, 1.0), repeat=d)), float).reshape(2 ** d, d)


def _norm_upper(A: jax.Array, G: jax.Array) -> jax.Array:
    """max over z in [-1, 1]^d of ||A + G z|| (per time step): A (N, k), G (N, k, d)."""
    d = G.shape[-1]
    if d <= VERTEX_DIMS:
        V = jnp.asarray(_vertices(d), A.dtype)
        Y = A[..., None] + jnp.einsum("nkd,vd->nkv", G, V)
        return jnp.max(jnp.sqrt(jnp.sum(Y * Y, axis=1)), axis=-1)
    colnorm = jnp.sqrt(jnp.sum(G * G, axis=1))  # (N, d)
    _, idx = jax.lax.top_k(colnorm, VERTEX_DIMS)  # (N, VERTEX_DIMS)
    dims = jnp.arange(d, dtype=idx.dtype)[None, None, :]
    chosen = jnp.any(idx[..., None] == dims, axis=-2)  # (N, d)
    rest = jnp.sum(jnp.where(chosen, 0.0, colnorm), axis=-1)
    GS = jnp.take_along_axis(G, idx[:, None, :], axis=2)
    V = jnp.asarray(_vertices(VERTEX_DIMS), A.dtype)
    Y = A[..., None] + jnp.einsum("nkd,vd->nkv", GS, V)
    return jnp.max(jnp.sqrt(jnp.sum(Y * Y, axis=1)), axis=-1) + rest


def _box_minimiser(A: jax.Array, G: jax.Array) -> jax.Array:
    """An approximate argmin over z in [-1, 1]^d of ||A + G z||^2 (FISTA, per time step)."""
    lipschitz = jnp.sum(G * G, axis=(1, 2))
    step = jnp.where(lipschitz > 0, 1.0 / jnp.where(lipschitz > 0, lipschitz, 1.0), 0.0)
    z0 = jnp.zeros(G.shape[::2], A.dtype)  # (N, d)

    def body(
        _: jax.Array, carry: tuple[jax.Array, jax.Array, jax.Array]
    ) -> tuple[jax.Array, jax.Array, jax.Array]:
        z, y, t = carry
        resid = A + jnp.einsum("nkd,nd->nk", G, y)
        grad = jnp.einsum("nkd,nk->nd", G, resid)
        z_new = jnp.clip(y - step[:, None] * grad, -1.0, 1.0)
        t_new = 0.5 * (1.0 + jnp.sqrt(1.0 + 4.0 * t * t))
        y_new = z_new + ((t - 1.0) / t_new) * (z_new - z)
        return z_new, y_new, t_new

    z, _, _ = jax.lax.fori_loop(0, DUAL_ITERATIONS, body, (z0, z0, jnp.asarray(1.0, A.dtype)))
    return z


def _norm_lower(A: jax.Array, G: jax.Array) -> jax.Array:
    """A sound lower bound on min over the box of ||A + G z||: the best of the dual bound
    u.A - sum_j |u.G_j| (any unit u; u from an approximate minimiser), the triangle bound and
    the distance from 0 to the coordinate box."""
    rad = jnp.sum(jnp.abs(G), axis=-1)  # (N, k)
    gap = jnp.maximum(jnp.maximum(A - rad, -A - rad), 0.0)
    coordinate = jnp.sqrt(jnp.sum(gap * gap, axis=-1))
    triangle = jnp.sqrt(jnp.sum(A * A, axis=-1)) - jnp.sum(jnp.sqrt(jnp.sum(G * G, axis=1)), -1)
    if G.shape[-1] == 0:
        return jnp.sqrt(jnp.sum(A * A, axis=-1))
    Ac, Gc = jax.lax.stop_gradient(A), jax.lax.stop_gradient(G)
    z = _box_minimiser(Ac, Gc)
    y = Ac + jnp.einsum("nkd,nd->nk", Gc, z)
    length = jnp.sqrt(jnp.sum(y * y, axis=-1, keepdims=True))
    u = jnp.where(length > 0, y / jnp.where(length > 0, length, 1.0), 0.0)
    dual = jnp.sum(u * A, axis=-1) - jnp.sum(jnp.abs(jnp.einsum("nk,nkd->nd", u, G)), axis=-1)
    return jnp.maximum(jnp.maximum(dual, triangle), jnp.maximum(coordinate, 0.0))


def affine_norm(args: list[Affine]) -> Pair:
    """Bounds on ||(f_1, ..., f_k)|| for affine f_i over the box, padded outward."""
    A = jnp.stack([f.a for f in args], axis=-1)  # (N, k)
    G = jnp.stack([f.G for f in args], axis=1)  # (N, k, d)
    err = sum(f.err for f in args)
    rad = jnp.sum(jnp.abs(G), axis=-1)
    coordinate_hi = jnp.sqrt(jnp.sum((jnp.abs(A) + rad) ** 2, axis=-1))
    hi = jnp.minimum(_norm_upper(A, G), coordinate_hi) + err
    lo = _norm_lower(A, G) - err
    scale = jnp.sum(jnp.abs(A) + rad, axis=-1)
    lo, hi = iv.pad(lo, hi, scale)
    return jnp.maximum(lo, 0.0), hi
