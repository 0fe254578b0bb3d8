"""Window reductions on NumPy arrays: monoids, prefix scans, sliding and shifted windows.

The NumPy twin of :mod:`.reductions`, for :mod:`.numpy_eval`: bounded windows by the van
Herk / Gil-Werman decomposition (block suffix combined with the next block's prefix), a
single ufunc by its ``accumulate``, any other monoid (the clamps of until / since) by a
work-efficient pairwise scan, O(N) work in O(log N) vectorised passes.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

#: Elements of a window reduction on NumPy arrays (``reductions.Elems`` is the JAX one).
NpElems = tuple[np.ndarray, ...]


# ----------------------------------------------------------------------------- monoids


class Monoid(NamedTuple):
    """An associative combine on tuples of arrays, its identity, and (for a single array
    combined by a NumPy ufunc) that ufunc, whose ``accumulate`` gives the cumulative combine."""

    combine: Callable[[NpElems, NpElems], NpElems]
    identity: tuple[float, ...]
    ufunc: np.ufunc | None = None


MAX = Monoid(lambda a, b: (np.maximum(a[0], b[0]),), (-np.inf,), np.maximum)
MIN = Monoid(lambda a, b: (np.minimum(a[0], b[0]),), (np.inf,), np.minimum)


def _clip(x: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    # the order of jnp.clip (maximum with lo, then minimum with hi): NaN in any operand wins
    return np.minimum(hi, np.maximum(lo, x))


def _clamp_combine(a: NpElems, b: NpElems) -> NpElems:
    """(clamp_a o clamp_b): clamp x to [b.lo, b.hi], then to [a.lo, a.hi]."""
    a_lo, a_hi = a
    b_lo, b_hi = b
    return _clip(b_lo, a_lo, a_hi), _clip(b_hi, a_lo, a_hi)


#: Exact until/since steps x -> min(phi, max(psi, x)) are clamps [min(phi, psi), phi].
CLAMP = Monoid(_clamp_combine, (-np.inf, np.inf))


def clamp_elements(phi: np.ndarray, psi: np.ndarray) -> NpElems:
    """The until step x -> min(phi, max(psi, x)) as the clamp [min(phi, psi), phi]."""
    return np.minimum(phi, psi), phi


# ----------------------------------------------------------------------------- scans


def _pairwise_prefix(elems: NpElems, combine: Callable[[NpElems, NpElems], NpElems],
                     identity: tuple[float, ...]) -> NpElems:
    """Inclusive prefix combine along the last axis: e0 o e1 o ... o ej at j.

    Adjacent pairs are combined, the half-length sequence is scanned recursively, and the
    even positions are filled from it: O(L) work, O(log L) vectorised passes.
    """
    length = elems[0].shape[-1]
    if length == 1:
        return elems
    if length % 2:
        pad = (*elems[0].shape[:-1], 1)
        padded = tuple(
            np.concatenate([e, np.full(pad, v)], axis=-1) for e, v in zip(elems, identity)
        )
        return tuple(p[..., :length] for p in _pairwise_prefix(padded, combine, identity))
    even = tuple(e[..., 0::2] for e in elems)
    odd = tuple(e[..., 1::2] for e in elems)
    pairs = _pairwise_prefix(combine(even, odd), combine, identity)
    fill = combine(tuple(p[..., :-1] for p in pairs), tuple(e[..., 1:] for e in even))
    out = []
    for e, p, f in zip(elems, pairs, fill):
        o = np.empty_like(e)
        o[..., 1::2] = p
        o[..., 0] = e[..., 0]
        o[..., 2::2] = f
        out.append(o)
    return tuple(out)


def cumulative(elems: NpElems, monoid: Monoid, *, reverse: bool = False) -> NpElems:
    """Inclusive prefix (or, with ``reverse``, suffix) combine along the last axis.

    prefix[..., j] = e[..., 0] o ... o e[..., j]; suffix[..., j] = e[..., j] o ... o e[..., -1].
    """
    if monoid.ufunc is not None:
        (x,) = elems
        if reverse:
            return (monoid.ufunc.accumulate(x[..., ::-1], axis=-1)[..., ::-1],)
        return (monoid.ufunc.accumulate(x, axis=-1),)
    if not reverse:
        return _pairwise_prefix(elems, monoid.combine, monoid.identity)

    # a suffix combine is the prefix combine of the reversed sequence under the flipped order
    def flipped(x: NpElems, y: NpElems) -> NpElems:
        return monoid.combine(y, x)

    backwards = tuple(e[..., ::-1] for e in elems)
    return tuple(o[..., ::-1] for o in _pairwise_prefix(backwards, flipped, monoid.identity))


def sliding(elems: NpElems, length: int | None, monoid: Monoid) -> NpElems:
    """R[s] = e[s] o e[s+1] o ... o e[min(s + length - 1, N - 1)]; ``length=None``: to N - 1."""
    n = elems[0].shape[0]
    if length is not None and length <= 1:
        return elems
    if length is None or length >= n:
        return cumulative(elems, monoid, reverse=True)
    blocks = -(-n // length) + 1
    padded = blocks * length
    shaped = tuple(
        np.concatenate([e, np.full(padded - n, v)]).reshape(blocks, length)
        for e, v in zip(elems, monoid.identity)
    )
    prefix = cumulative(shaped, monoid)
    suffix = cumulative(shaped, monoid, reverse=True)
    prefix = tuple(p.reshape(padded)[length - 1 : length - 1 + n] for p in prefix)
    suffix = tuple(s.reshape(padded)[:n] for s in suffix)
    joined = monoid.combine(suffix, prefix)
    starts = (np.arange(n) % length) == 0
    return tuple(np.where(starts, s, j) for s, j in zip(suffix, joined))


def _shift_clamped(elems: NpElems, lo: int) -> NpElems:
    """out[t] = e[min(t + lo, N - 1)]: the signal is constant after its last sample."""
    if lo == 0:
        return elems
    n = elems[0].shape[0]
    lo = min(lo, n - 1)
    return tuple(np.concatenate([e[lo:], np.full(lo, e[-1])]) for e in elems)


def _shift_empty(elems: NpElems, lo: int, monoid: Monoid) -> NpElems:
    """out[s] = e[s + lo], or the identity past the end (an empty window)."""
    if lo == 0:
        return elems
    n = elems[0].shape[0]
    fill = min(lo, n)
    return tuple(
        np.concatenate([e[lo:], np.full(fill, v)])[:n] for e, v in zip(elems, monoid.identity)
    )


def _length(lo: int, hi: int | None) -> int | None:
    return None if hi is None else hi - lo + 1


def future_window(elems: NpElems, lo: int, hi: int | None, monoid: Monoid) -> NpElems:
    """out[t] = combine over the samples min(t + j, N - 1), j = lo..hi, in time order."""
    return _shift_clamped(sliding(elems, _length(lo, hi), monoid), lo)


def past_window(elems: NpElems, lo: int, hi: int | None, monoid: Monoid) -> NpElems:
    """out[t] = combine over samples t - j >= 0, j = lo..hi, latest first; identity if none."""
    backwards = tuple(e[::-1] for e in elems)
    out = _shift_empty(sliding(backwards, _length(lo, hi), monoid), lo, monoid)
    return tuple(e[::-1] for e in out)
