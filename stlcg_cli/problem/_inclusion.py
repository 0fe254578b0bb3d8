"""Interval inclusion functions: sound enclosures of arithmetic and elementary functions.

An interval is a pair ``(lo, hi)`` of same-shaped arrays. Every function here returns an
interval that contains f(x) for every x in its argument intervals, padded outward by a small
relative margin (``REL``) plus a tiny absolute one (``ABS``) so that floating-point rounding
in the bound's own evaluation cannot make it exclude a true value. Where the exact function
may be undefined (sqrt or log of a negative, a division by an interval holding zero) the
bounds are NaN: NaN propagates through every max and min, and the certifier reads a NaN
lower bound as -inf (no claim), which is conservative.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import jax
import jax.numpy as jnp

Pair = tuple[jax.Array, jax.Array]

#: Relative outward padding per operation (float64 rounding is ~1e-16 per operation).
REL = 1e-12
#: Absolute outward padding per operation.
ABS = 1e-14


def magnitude(x: Pair) -> jax.Array:
    """max(|lo|, |hi|): the scale of an interval, for padding."""
    return jnp.maximum(jnp.abs(x[0]), jnp.abs(x[1]))


def sum_arrays(xs: Sequence[jax.Array]) -> jax.Array:
    """The elementwise sum of one or more arrays."""
    out = xs[0]
    for x in xs[1:]:
        out = out + x
    return out


def pad(lo: jax.Array, hi: jax.Array, scale: jax.Array | float = 0.0) -> Pair:
    """Widen [lo, hi] by REL * (scale + |bound|) + ABS on each side; infinite bounds stay."""
    lo_pad = REL * (scale + jnp.abs(lo)) + ABS
    hi_pad = REL * (scale + jnp.abs(hi)) + ABS
    return (
        jnp.where(jnp.isfinite(lo), lo - lo_pad, lo),
        jnp.where(jnp.isfinite(hi), hi + hi_pad, hi),
    )


def point(x: jax.Array) -> Pair:
    """The degenerate interval [x, x]."""
    return x, x


def neg(x: Pair) -> Pair:
    return -x[1], -x[0]


def add(a: Pair, b: Pair) -> Pair:
    return pad(a[0] + b[0], a[1] + b[1], magnitude(a) + magnitude(b))


def sub(a: Pair, b: Pair) -> Pair:
    return pad(a[0] - b[1], a[1] - b[0], magnitude(a) + magnitude(b))


def mul(a: Pair, b: Pair) -> Pair:
    products = jnp.stack(jnp.broadcast_arrays(a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1]))
    return pad(jnp.min(products, axis=0), jnp.max(products, axis=0))


def reciprocal(x: Pair) -> Pair:
    """1 / x; NaN when the interval holds zero (the exact value may be inf or undefined)."""
    lo, hi = x
    holds_zero = (lo <= 0) & (hi >= 0)
    nan = jnp.full_like(lo, jnp.nan)
    return pad(jnp.where(holds_zero, nan, 1.0 / hi), jnp.where(holds_zero, nan, 1.0 / lo))


def div(a: Pair, b: Pair) -> Pair:
    return mul(a, reciprocal(b))


def absolute(x: Pair) -> Pair:
    lo, hi = x
    out_lo = jnp.where(lo >= 0, lo, jnp.where(hi <= 0, -hi, 0.0))
    out_hi = jnp.maximum(jnp.abs(lo), jnp.abs(hi))
    return out_lo, out_hi


def square(x: Pair) -> Pair:
    a = absolute(x)
    lo, hi = pad(a[0] * a[0], a[1] * a[1])
    return jnp.maximum(lo, 0.0), hi


def integer_power(x: Pair, n: int) -> Pair:
    """x ** n for a whole number n (negative n through the reciprocal)."""
    if n == 0:
        one = jnp.ones_like(x[0])
        return one, one
    if n < 0:
        return reciprocal(integer_power(x, -n))
    if n % 2 == 0:
        a = absolute(x)
        lo, hi = pad(a[0] ** n, a[1] ** n)
        return jnp.maximum(lo, 0.0), hi
    return pad(x[0] ** n, x[1] ** n)


def sqrt(x: Pair) -> Pair:
    lo, hi = x
    lo_out, hi_out = pad(jnp.sqrt(jnp.where(lo >= 0, lo, jnp.nan)), jnp.sqrt(hi))
    return jnp.where(jnp.isnan(lo_out), lo_out, jnp.maximum(lo_out, 0.0)), hi_out


def exp(x: Pair) -> Pair:
    lo, hi = pad(jnp.exp(x[0]), jnp.exp(x[1]))
    return jnp.maximum(lo, 0.0), hi


def log(x: Pair) -> Pair:
    lo, hi = x
    return pad(jnp.log(jnp.where(lo >= 0, lo, jnp.nan)), jnp.log(hi))


def power(x: Pair, p: Pair) -> Pair:
    """x ** p; a constant whole exponent uses ``integer_power``, otherwise exp(p log x)."""
    return exp(mul(p, log(x)))


def _periodic(
    x: Pair, fn: Callable[[jax.Array], jax.Array], peak: float, trough: float
) -> Pair:
    """Enclosure of a 2 pi-periodic function with one maximum (at ``peak``) and one minimum."""
    lo, hi = x
    two_pi = 2.0 * math.pi

    def reaches(at: float) -> jax.Array:
        # is there an integer k with at + 2 pi k in [lo, hi]? (rounding widened outward)
        first = jnp.ceil((lo - at) / two_pi - 1e-9)
        return at + two_pi * first <= hi + 1e-9 * (1.0 + jnp.abs(hi))

    wide = ~(hi - lo < two_pi) | ~jnp.isfinite(lo) | ~jnp.isfinite(hi)
    f_lo, f_hi = fn(lo), fn(hi)
    top = jnp.where(wide | reaches(peak), 1.0, jnp.maximum(f_lo, f_hi))
    bottom = jnp.where(wide | reaches(trough), -1.0, jnp.minimum(f_lo, f_hi))
    scale = 1.0 + magnitude(x)
    out_lo, out_hi = pad(bottom, top, scale)
    return jnp.maximum(out_lo, -1.0), jnp.minimum(out_hi, 1.0)


def sin(x: Pair) -> Pair:
    return _periodic(x, jnp.sin, math.pi / 2, -math.pi / 2)


def cos(x: Pair) -> Pair:
    return _periodic(x, jnp.cos, 0.0, math.pi)


def minimum(*xs: Pair) -> Pair:
    lo = xs[0][0]
    hi = xs[0][1]
    for x in xs[1:]:
        lo, hi = jnp.minimum(lo, x[0]), jnp.minimum(hi, x[1])
    return lo, hi


def maximum(*xs: Pair) -> Pair:
    lo = xs[0][0]
    hi = xs[0][1]
    for x in xs[1:]:
        lo, hi = jnp.maximum(lo, x[0]), jnp.maximum(hi, x[1])
    return lo, hi


def norm(*xs: Pair) -> Pair:
    """Euclidean norm of the vector (x_1, ..., x_k), each x_i in its interval."""
    squares = [square(x) for x in xs]
    lo_sq, hi_sq = pad(sum_arrays([s[0] for s in squares]), sum_arrays([s[1] for s in squares]))
    return sqrt((jnp.maximum(lo_sq, 0.0), hi_sq))
