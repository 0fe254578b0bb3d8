"""Linear-time windowed reductions over traces for any associative operation.

A *monoid* is an associative ``combine`` on tuples of arrays with leading time axis plus an
``identity`` element. Sliding windows use the van Herk / Gil-Werman block decomposition (each
window is a block suffix combined with the next block's prefix), so the cost is O(N) whatever
the window length; unbounded windows are a suffix combine. Cumulative combines are blocked
``lax.scan``s of depth O(sqrt L) (cheap to compile and to differentiate, unlike a fully
unrolled associative scan). Nothing loops over time steps in Python and nothing allocates
N x N.

Four monoids cover the STL semantics:

* ``MAX`` and ``MIN`` for exact F, G, O, H;
* ``LOGSUMEXP`` (values pre-scaled by k) for the smooth ones;
* ``CLAMP`` for exact until/since: x -> min(phi, max(psi, x)) composes into another clamp;
* ``MOBIUS`` for smooth until/since: in z = exp(k x), x -> smin(phi, smax(psi, x)) is the
  Mobius map z -> a(b + z)/(a + b + z), and Mobius maps compose as 2 x 2 matrices, kept here
  in log space and normalised so the lower-right entry is 1.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
from jax import lax

Elems = tuple[jax.Array, ...]

#: Magnitude that stands in for infinity in the smooth (k-scaled) domain. Finite, so that
#: sums and gradients never meet inf - inf; values beyond half of it are read back as +-inf.
BIG = 1e30


class Monoid(NamedTuple):
    """An associative combine on tuples of arrays and its identity element."""

    combine: Callable[[Elems, Elems], Elems]
    identity: Callable[[tuple[int, ...], Any], Elems]


def _const(*values: float) -> Callable[[tuple[int, ...], Any], Elems]:
    def identity(shape: tuple[int, ...], dtype: Any) -> Elems:
        return tuple(jnp.full(shape, v, dtype) for v in values)

    return identity


MAX = Monoid(lambda a, b: (jnp.maximum(a[0], b[0]),), _const(-jnp.inf))
MIN = Monoid(lambda a, b: (jnp.minimum(a[0], b[0]),), _const(jnp.inf))
LOGSUMEXP = Monoid(lambda a, b: (jnp.logaddexp(a[0], b[0]),), _const(-BIG))


def _clamp_combine(a: Elems, b: Elems) -> Elems:
    """(clamp_a o clamp_b): clamp x to [b.lo, b.hi], then to [a.lo, a.hi]."""
    a_lo, a_hi = a
    b_lo, b_hi = b
    return jnp.clip(b_lo, a_lo, a_hi), jnp.clip(b_hi, a_lo, a_hi)


CLAMP = Monoid(_clamp_combine, _const(-jnp.inf, jnp.inf))


def _mobius_combine(a: Elems, b: Elems) -> Elems:
    """Log-space product of normalised Mobius matrices [[a, b], [c, 1]] (a applied last)."""
    aa, ab, ac = a
    ba, bb, bc = b
    na = jnp.logaddexp(aa + ba, ab + bc)
    nb = jnp.logaddexp(aa + bb, ab)
    nc = jnp.logaddexp(ac + ba, bc)
    nd = jnp.logaddexp(ac + bb, 0.0)
    return na - nd, nb - nd, nc - nd


MOBIUS = Monoid(_mobius_combine, _const(0.0, -4 * BIG, -4 * BIG))


def clamp_elements(phi: jax.Array, psi: jax.Array) -> Elems:
    """Exact until step x -> min(phi, max(psi, x)) as the clamp [min(phi, psi), phi]."""
    return jnp.minimum(phi, psi), phi


def mobius_elements(phi: jax.Array, psi: jax.Array) -> Elems:
    """Smooth until step x -> smin(phi, smax(psi, x)) for k-scaled phi, psi (log-space entries).

    Written so that no sum cancels a huge term: phi or psi at +-BIG (true/false) stay exact.
    """
    lo = jnp.minimum(phi, psi)
    la = -jax.nn.softplus(psi - phi)
    lb = lo - jax.nn.softplus(-jnp.abs(phi - psi))
    lc = -jnp.logaddexp(phi, psi)
    return la, lb, lc


def _flip(combine: Callable[[Elems, Elems], Elems]) -> Callable[[Elems, Elems], Elems]:
    return lambda x, y: combine(y, x)


#: Rows at most this long are scanned directly; longer ones in blocks of about sqrt(length).
_DIRECT = 512


def _scan_rows(elems: Elems, monoid: Monoid, reverse: bool) -> Elems:
    """Inclusive cumulative combine along axis 1 by one ``lax.scan`` over that axis."""
    step_combine = monoid.combine if reverse else _flip(monoid.combine)

    def step(carry: Elems, x: Elems) -> tuple[Elems, Elems]:
        out = step_combine(x, carry)
        return out, out

    columns = tuple(jnp.moveaxis(e, 1, 0) for e in elems)
    init = monoid.identity(elems[0].shape[:1] + elems[0].shape[2:], elems[0].dtype)
    _, out = lax.scan(step, init, columns, reverse=reverse)
    return tuple(jnp.moveaxis(o, 0, 1) for o in out)


def cumulative(elems: Elems, monoid: Monoid, *, reverse: bool = False) -> Elems:
    """Inclusive prefix (or, with ``reverse``, suffix) combine along axis 1 of (M, L) arrays.

    prefix[m, j] = e[m, 0] o ... o e[m, j]; suffix[m, j] = e[m, j] o ... o e[m, L - 1].
    Long rows are split into blocks of about sqrt(L): a scan inside the blocks and one across
    them, so the sequential depth is O(sqrt L) and the work O(L).
    """
    rows, length = elems[0].shape
    if length <= _DIRECT:
        return _scan_rows(elems, monoid, reverse)
    width = int(-(-length**0.5 // 1))
    count = -(-length // width)
    padded = count * width
    pad = monoid.identity((rows, padded - length), elems[0].dtype)
    blocks = tuple(
        jnp.concatenate([e, p], axis=1).reshape(rows * count, width) for e, p in zip(elems, pad)
    )
    inner = _scan_rows(blocks, monoid, reverse)
    edge = 0 if reverse else width - 1
    totals = tuple(x[:, edge].reshape(rows, count) for x in inner)
    outer = _scan_rows(totals, monoid, reverse)
    ident = monoid.identity((rows, 1), elems[0].dtype)
    if reverse:  # blocks after this one
        carry = tuple(jnp.concatenate([o[:, 1:], i], axis=1) for o, i in zip(outer, ident))
        joined = monoid.combine(
            tuple(x.reshape(rows, count, width) for x in inner),
            tuple(c[:, :, None] for c in carry),
        )
    else:  # blocks before this one
        carry = tuple(jnp.concatenate([i, o[:, :-1]], axis=1) for o, i in zip(outer, ident))
        joined = monoid.combine(
            tuple(c[:, :, None] for c in carry),
            tuple(x.reshape(rows, count, width) for x in inner),
        )
    return tuple(j.reshape(rows, padded)[:, :length] for j in joined)


def sliding(elems: Elems, length: int | None, monoid: Monoid) -> Elems:
    """R[s] = e[s] o e[s+1] o ... o e[min(s + length - 1, N - 1)]; ``length=None``: to N - 1."""
    n = elems[0].shape[0]
    if length is not None and length <= 1:
        return elems
    if length is None or length >= n:
        out = cumulative(tuple(e[None, :] for e in elems), monoid, reverse=True)
        return tuple(o[0] for o in out)
    blocks = -(-n // length) + 1
    padded = blocks * length
    dtype = elems[0].dtype
    pad = monoid.identity((padded - n,), dtype)
    shaped = tuple(
        jnp.concatenate([e, p]).reshape(blocks, length) for e, p in zip(elems, pad)
    )
    prefix = cumulative(shaped, monoid)
    suffix = cumulative(shaped, monoid, reverse=True)
    prefix = tuple(p.reshape(padded)[length - 1 : length - 1 + n] for p in prefix)
    suffix = tuple(s.reshape(padded)[:n] for s in suffix)
    joined = monoid.combine(suffix, prefix)
    starts = (jnp.arange(n) % length) == 0
    return tuple(jnp.where(starts, s, j) for s, j in zip(suffix, joined))


def _shift_clamped(elems: Elems, lo: int) -> Elems:
    """out[t] = e[min(t + lo, N - 1)]: the signal is constant after its last sample."""
    if lo == 0:
        return elems
    n = elems[0].shape[0]
    lo = min(lo, n - 1)
    return tuple(jnp.concatenate([e[lo:], jnp.broadcast_to(e[-1], (lo,))]) for e in elems)


def _shift_empty(elems: Elems, lo: int, monoid: Monoid) -> Elems:
    """out[s] = e[s + lo], or the identity past the end (an empty window)."""
    if lo == 0:
        return elems
    n = elems[0].shape[0]
    fill = monoid.identity((min(lo, n),), elems[0].dtype)
    return tuple(jnp.concatenate([e[lo:], f])[:n] for e, f in zip(elems, fill))


def _length(lo: int, hi: int | None) -> int | None:
    return None if hi is None else hi - lo + 1


def future_window(elems: Elems, lo: int, hi: int | None, monoid: Monoid) -> Elems:
    """out[t] = combine over the samples min(t + j, N - 1), j = lo..hi, in time order."""
    return _shift_clamped(sliding(elems, _length(lo, hi), monoid), lo)


def past_window(elems: Elems, lo: int, hi: int | None, monoid: Monoid) -> Elems:
    """out[t] = combine over samples t - j >= 0, j = lo..hi, latest first; identity if none."""
    reversed_elems = tuple(e[::-1] for e in elems)
    out = _shift_empty(sliding(reversed_elems, _length(lo, hi), monoid), lo, monoid)
    return tuple(e[::-1] for e in out)
