"""Expression bounds over a box: affine forms, norms of affine maps, and sampled checks."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from stlcg_cli.problem import (
    VERTEX_DIMS,
    Affine,
    ExpressionBounder,
    affine_norm,
    to_pair,
)
from stlcg_cli.stl.expressions import compile_expression
from stlcg_cli.stl.parser import parse_expression


def affine_family(rng, n: int, d: int, names=("x", "y", "z"), scale=1.0):
    return {s: (rng.normal(size=n), scale * rng.normal(size=(n, d))) for s in names}


def box_samples(rng, d: int, k: int = 200) -> np.ndarray:
    z = rng.uniform(-1, 1, size=(k, d))
    z[: min(k, 2**d)] = np.sign(rng.uniform(-1, 1, size=(min(k, 2**d), d)))  # some corners
    return z


def values_at(family, z: np.ndarray, names) -> np.ndarray:
    """(k, n, len(names)) signal tables at the sampled z."""
    return np.stack([family[s][0][None] + np.einsum("nd,kd->kn", family[s][1], z)
                     for s in names], axis=-1)


@pytest.mark.parametrize("d", [1, 3, VERTEX_DIMS + 4])
def test_affine_norm_brackets_sampled_norms(d):
    rng = np.random.default_rng(d)
    n = 20
    fam = affine_family(rng, n, d, names=("a", "b", "c"), scale=0.4)
    args = [Affine(jnp.asarray(fam[s][0]), jnp.asarray(fam[s][1]), jnp.zeros(n)) for s in fam]
    lo, hi = (np.asarray(v) for v in affine_norm(args))
    z = box_samples(rng, d, 500)
    norms = np.linalg.norm(values_at(fam, z, list(fam)), axis=-1)  # (k, n)
    assert np.all(norms >= lo - 1e-12) and np.all(norms <= hi + 1e-12)
    if d <= VERTEX_DIMS:  # the maximum is attained at a vertex, enumerated exactly
        V = np.array(np.meshgrid(*[[-1.0, 1.0]] * d)).reshape(d, -1).T
        vmax = np.linalg.norm(values_at(fam, V, list(fam)), axis=-1).max(axis=0)
        np.testing.assert_allclose(hi, vmax, rtol=1e-9, atol=1e-12)


def test_affine_norm_lower_bound_is_nearly_exact():
    """The dual bound comes close to a brute-force minimum on a 2-D box."""
    rng = np.random.default_rng(7)
    n = 6
    fam = affine_family(rng, n, 2, names=("a", "b"), scale=0.8)
    args = [Affine(jnp.asarray(fam[s][0]), jnp.asarray(fam[s][1]), jnp.zeros(n)) for s in fam]
    lo, _ = (np.asarray(v) for v in affine_norm(args))
    g = np.linspace(-1, 1, 401)
    z = np.stack(np.meshgrid(g, g), -1).reshape(-1, 2)
    brute = np.linalg.norm(values_at(fam, z, ["a", "b"]), axis=-1).min(axis=0)
    assert np.all(lo <= brute + 1e-12)
    np.testing.assert_allclose(lo, brute, atol=2e-3)


EXPRESSIONS = [
    "x + 2 * y - z / 4",
    "-(x - y) * 3",
    "norm(x - 1, y + 0.5)",
    "norm(x, 2 * y, z - x)",
    "abs(x) + max(y, z) - min(x, 0.5)",
    "x * y - z ^ 2",
    "sin(x) + cos(2 * y)",
    "sqrt(x ^ 2 + 1) + exp(y / 4)",
    "log(norm(x, y) + 0.1)",
    "x / (abs(y) + 0.5)",
    "(x + y) ^ 3",
    "2 ^ 3 * x + norm(3, 4)",
]


@pytest.mark.parametrize("text", EXPRESSIONS)
@pytest.mark.parametrize("leaf_kind", ["affine", "interval"])
def test_expression_bounds_enclose_sampled_values(text, leaf_kind):
    rng = np.random.default_rng(len(text))
    n, d = 12, 3
    names = ("x", "y", "z")
    fam = affine_family(rng, n, d, names, scale=0.3)
    leaves = {}
    for s in names:
        form = Affine(jnp.asarray(fam[s][0]), jnp.asarray(fam[s][1]), jnp.zeros(n))
        leaves[s] = form if leaf_kind == "affine" else to_pair(form, n)
    node = parse_expression(text)
    lo, hi = (np.asarray(v) for v in ExpressionBounder(leaves, {}, n).pair(node))
    fn = jax.vmap(compile_expression(node, {s: i for i, s in enumerate(names)}))
    values = np.broadcast_to(np.asarray(fn(jnp.asarray(values_at(fam, box_samples(rng, d),
                                                                   names)))), (200, n))
    assert not np.isnan(lo).any()
    assert np.all(values >= lo - 1e-12), text
    assert np.all(values <= hi + 1e-12), text


def test_declared_signals_are_substituted_and_sums_stay_affine():
    n, d = 5, 2
    rng = np.random.default_rng(3)
    fam = affine_family(rng, n, d, ("px", "py"))
    leaves = {s: Affine(jnp.asarray(a), jnp.asarray(G), jnp.zeros(n)) for s, (a, G) in
              fam.items()}
    signals = {"e": parse_expression("px - py"), "r": parse_expression("norm(px, py)")}
    bounder = ExpressionBounder(leaves, signals, n)
    e = bounder.form(parse_expression("2 * e + 1"))
    assert isinstance(e, Affine)  # exact: the range is a +- sum |G|
    np.testing.assert_allclose(np.asarray(e.a), 2 * (fam["px"][0] - fam["py"][0]) + 1)
    lo, hi = bounder.pair(parse_expression("r - 2"))
    assert np.all(np.asarray(hi) >= np.asarray(lo))
