"""Interval inclusion functions against sampling: every sampled f(x) lies inside the bounds."""

from __future__ import annotations

import math
import zlib

import jax.numpy as jnp
import numpy as np
import pytest

from stlcg_cli.problem import inclusion as iv


def random_intervals(rng: np.random.Generator, n: int, scale: float = 3.0, positive=False):
    a = rng.uniform(-scale, scale, n)
    b = a + rng.exponential(scale / 2, n) * (rng.uniform(size=n) < 0.9)  # some degenerate
    if positive:
        a, b = np.abs(a) + 1e-3, np.abs(a) + 1e-3 + (b - a)
    return a, b


def samples(lo: np.ndarray, hi: np.ndarray, rng: np.random.Generator, k: int = 64):
    """k points per interval: both ends and uniform ones in between, shape (k, n)."""
    u = rng.uniform(size=(k, lo.size))
    u[0], u[1] = 0.0, 1.0
    return lo + u * (hi - lo)


def assert_encloses(bounds, values):
    lo, hi = (np.asarray(b) for b in bounds)
    assert not np.isnan(lo).any() and not np.isnan(hi).any()
    assert np.all(values >= lo), (values.min(axis=0) - lo).min()
    assert np.all(values <= hi), (values.max(axis=0) - hi).max()


UNARY = [
    ("neg", iv.neg, np.negative, False, 3.0),
    ("abs", iv.absolute, np.abs, False, 3.0),
    ("square", iv.square, np.square, False, 3.0),
    ("sqrt", iv.sqrt, np.sqrt, True, 3.0),
    ("exp", iv.exp, np.exp, False, 3.0),
    ("log", iv.log, np.log, True, 3.0),
    ("sin", iv.sin, np.sin, False, 8.0),
    ("cos", iv.cos, np.cos, False, 8.0),
    ("sin_small", iv.sin, np.sin, False, 0.5),
    ("cube", lambda x: iv.integer_power(x, 3), lambda x: x**3, False, 3.0),
    ("fourth", lambda x: iv.integer_power(x, 4), lambda x: x**4, False, 3.0),
    ("inverse_square", lambda x: iv.integer_power(x, -2), lambda x: x**-2.0, True, 3.0),
]


@pytest.mark.parametrize(("name", "fn", "ref", "positive", "scale"), UNARY,
                         ids=[u[0] for u in UNARY])
def test_unary_inclusions_enclose_samples(name, fn, ref, positive, scale):
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    lo, hi = random_intervals(rng, 400, scale, positive)
    bounds = fn((jnp.asarray(lo), jnp.asarray(hi)))
    assert_encloses(bounds, ref(samples(lo, hi, rng)))


BINARY = [
    ("add", iv.add, np.add, ""),
    ("sub", iv.sub, np.subtract, ""),
    ("mul", iv.mul, np.multiply, ""),
    ("div", iv.div, np.divide, "b"),
    ("power", iv.power, np.power, "a"),
    ("min", iv.minimum, np.minimum, ""),
    ("max", iv.maximum, np.maximum, ""),
    ("norm", iv.norm, np.hypot, ""),
]


@pytest.mark.parametrize(("name", "fn", "ref", "positive"), BINARY, ids=[b[0] for b in BINARY])
def test_binary_inclusions_enclose_samples(name, fn, ref, positive):
    """``positive`` names the operand kept away from zero (a divisor, a power's base)."""
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    a = random_intervals(rng, 300, positive="a" in positive)
    b = random_intervals(rng, 300, positive="b" in positive)
    bounds = fn(tuple(map(jnp.asarray, a)), tuple(map(jnp.asarray, b)))
    xa, xb = samples(*a, rng), samples(*b, rng)
    assert_encloses(bounds, ref(xa, xb))


def test_sin_and_cos_know_their_extremes():
    lo, hi = iv.sin((jnp.asarray([0.0, 1.0]), jnp.asarray([math.pi, 1.2])))
    assert float(hi[0]) >= 1.0 and float(lo[0]) <= 1e-12
    assert float(hi[1]) < 1.0 and float(lo[1]) > 0.84  # monotone piece: tight
    lo, hi = iv.cos((jnp.asarray([-0.1]), jnp.asarray([0.1])))
    assert float(hi[0]) >= 1.0 and float(lo[0]) == pytest.approx(math.cos(0.1), abs=1e-9)


def test_undefined_values_give_nan_bounds():
    x = (jnp.asarray([-1.0]), jnp.asarray([1.0]))
    assert np.isnan(np.asarray(iv.sqrt(x)[0])).all()
    assert np.isnan(np.asarray(iv.log(x)[0])).all()
    assert np.isnan(np.asarray(iv.div((jnp.ones(1), jnp.ones(1)), x)[0])).all()


def test_padding_is_outward_and_small():
    lo, hi = iv.add((jnp.asarray([1.0]), jnp.asarray([2.0])), (jnp.asarray([1e8]),
                                                              jnp.asarray([1e8])))
    assert float(lo[0]) < 1e8 + 1.0 and float(hi[0]) > 1e8 + 2.0
    assert float(hi[0] - lo[0]) < 1.0 + 1e-3
    inf = iv.pad(jnp.asarray([-jnp.inf]), jnp.asarray([jnp.inf]))
    assert np.isneginf(np.asarray(inf[0])).all() and np.isposinf(np.asarray(inf[1])).all()
