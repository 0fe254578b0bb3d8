"""Interval evaluation of formula trees: over random formulas and random affine signal families
x(t) = a(t) + b(t) . z with z in a box, the (lo, hi) traces bracket the exact robustness trace
at every sampled z (and at every time step, not only t = 0)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from stlcg_cli.certify import collect_predicates, formula_bounds
from stlcg_cli.problem import Affine, ExpressionBounder, to_pair
from stlcg_cli.stl.compile import compile_formula
from stlcg_cli.stl.parser import parse_formula
from tests.stl.reference import to_text
from tests.stl.strategies import DTS, SIGNALS, examples, formulas


def bracket(formula, dt: float, family, leaf_kinds, z: np.ndarray):
    """(lo, hi) traces from the interval evaluation and the exact traces at each z."""
    n = next(iter(family.values()))[1].shape[0]
    preds = collect_predicates([formula])
    evaluate = formula_bounds(formula, preds, dt)

    def bounds(fam):
        leaves = {}
        for s, (a, G) in fam.items():
            form = Affine(a, G, jnp.zeros(n))
            leaves[s] = form if leaf_kinds[s] == "affine" else to_pair(form, n)
        bounder = ExpressionBounder(leaves, {}, n)
        rows = []
        for p in preds:
            left, right = bounder.form(p.left), bounder.form(p.right)
            margin = (bounder.binary("-", left, right) if p.rel in (">", ">=")
                      else bounder.binary("-", right, left))
            rows.append(to_pair(margin, n))
        if not rows:
            return evaluate(jnp.zeros((0, n)), jnp.zeros((0, n)))
        return evaluate(jnp.stack([r[0] for r in rows]), jnp.stack([r[1] for r in rows]))

    exact_fn = jax.vmap(compile_formula(formula, SIGNALS, dt, at="all"))

    def both(fam, table):
        return *bounds(fam), exact_fn(table)

    table = np.stack([family[s][0][None] + np.einsum("nd,kd->kn", family[s][1], z)
                      for s in SIGNALS], axis=-1)
    fam = {s: (jnp.asarray(a), jnp.asarray(G)) for s, (a, G) in family.items()}
    lo, hi, exact = jax.jit(both)(fam, jnp.asarray(table))
    return np.asarray(lo), np.asarray(hi), np.asarray(exact)


@settings(max_examples=examples(20))
@given(
    node=st.sampled_from(DTS).flatmap(lambda dt: st.tuples(st.just(dt), formulas(dt, 3))),
    n=st.integers(1, 12),
    d=st.integers(1, 3),
    seed=st.integers(0, 2**31 - 1),
    kinds=st.fixed_dictionaries({s: st.sampled_from(("affine", "interval")) for s in SIGNALS}),
    rand=st.randoms(use_true_random=False),
)
def test_interval_evaluation_brackets_sampled_robustness(node, n, d, seed, kinds, rand):
    dt, tree = node
    formula = parse_formula(to_text(tree, rand))
    rng = np.random.default_rng(seed)
    family = {s: (rng.uniform(-1.5, 1.5, n), rng.uniform(-0.5, 0.5, (n, d))) for s in SIGNALS}
    z = rng.uniform(-1, 1, (48, d))
    z[:4] = np.sign(rng.uniform(-1, 1, (4, d)))
    lo, hi, exact = bracket(formula, dt, family, kinds, z)
    assert not np.isnan(lo).any() and not np.isnan(hi).any()
    assert np.all(lo <= hi)
    assert np.all(exact >= lo[None] - 1e-9), (lo, exact.min(axis=0))
    assert np.all(exact <= hi[None] + 1e-9), (hi, exact.max(axis=0))


def test_a_point_box_gives_the_exact_robustness():
    formula = parse_formula("(x > 0.2) U[1, 3] (G[0, 2] y <= 0.5) or not O (z >= 1)")
    rng = np.random.default_rng(0)
    n = 10
    family = {s: (rng.uniform(-1, 1, n), np.zeros((n, 1))) for s in SIGNALS}
    lo, hi, exact = bracket(formula, 1.0, family, dict.fromkeys(SIGNALS, "affine"),
                            np.zeros((1, 1)))
    np.testing.assert_allclose(lo, exact[0], atol=1e-9)
    np.testing.assert_allclose(hi, exact[0], atol=1e-9)
