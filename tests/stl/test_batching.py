"""compile_formula(batch=True): copies of one formula over other signals and numbers compile
once, vmapped; the robustness (exact and smooth, and its gradient) is the unbatched one's, and
the exact one the brute-force reference's."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stlcg_cli.stl import ast
from stlcg_cli.stl._batching import templates
from stlcg_cli.stl.compile import compile_formula, compile_smooth_formula
from stlcg_cli.stl.parser import parse_formula
from tests.stl.reference import exact_trace, to_text
from tests.stl.strategies import examples, formulas, random_trace, stack

BASE = ("x", "y", "z")


def renamed(node: object, suffix: str, shift: float) -> object:
    """The reference tuple with every signal renamed (x -> x<suffix>) and every constant of a
    comparison shifted by ``shift`` (exponents and intervals untouched)."""
    if isinstance(node, tuple):
        if node and node[0] == "sig":
            return ("sig", f"{node[1]}{suffix}")
        if node and node[0] == "num":
            return ("num", node[1] + shift)
        return tuple(renamed(child, suffix, shift) for child in node)
    return node


def copies(node: tuple, count: int) -> tuple:
    return ("and", *(renamed(node, str(i), 0.25 * i) for i in range(count)), node)


@settings(max_examples=examples(5))
@given(node=formulas(dt=1.0, max_depth=2), count=st.integers(2, 3), seed=st.integers(0, 99))
def test_batched_copies_equal_the_unbatched_formula_and_the_reference(node, count, seed):
    whole = copies(node, count)
    names = [*BASE, *(f"{s}{i}" for i in range(count) for s in BASE)]
    signals = random_trace(seed, 6, tuple(names))
    formula = parse_formula(to_text(whole))
    X = jnp.asarray(stack(signals, names))
    exact = jax.jit(compile_formula(formula, names, 1.0, at="all", batch=True))(X)
    np.testing.assert_allclose(np.asarray(exact), exact_trace(whole, signals, 1.0),
                               rtol=1e-12, atol=1e-12)
    smooth = [jax.jit(compile_formula(formula, names, 1.0, smoothing=7.0, batch=b))(X)
              for b in (False, True)]
    np.testing.assert_allclose(float(smooth[1]), float(smooth[0]), rtol=1e-10, atol=1e-12)


def test_the_gradient_of_the_batched_smooth_robustness_is_the_unbatched_one():
    text = ("G (norm(x0 - y0, z0) >= 0.5) and G (norm(x1 - y1, z1) >= 0.7) and "
            "F[0, 2] (x0 - z1 >= 0.1) and F[0, 2] (x1 - z0 >= 0.3) and z0 >= 1")
    names = [f"{s}{i}" for i in range(2) for s in BASE]
    X = jnp.asarray(stack(random_trace(3, 7, tuple(names)), names))
    formula = parse_formula(text)
    plain = compile_smooth_formula(formula, names, 1.0)
    batched = compile_smooth_formula(formula, names, 1.0, batch=True)
    k = jnp.asarray(7.0)
    assert float(batched(X, k)) == pytest.approx(float(plain(X, k)), rel=1e-12)
    np.testing.assert_allclose(np.asarray(jax.jit(jax.grad(batched))(X, k)),
                               np.asarray(jax.jit(jax.grad(plain))(X, k)), rtol=1e-9,
                               atol=1e-12)


def test_templates_group_copies_by_structure_not_by_names_or_numbers():
    phi = parse_formula("G (a - b >= 1) and G (c - d >= 2) and G (e - e >= 1) "
                        "and F (a - b >= 1) and G[0, 2] (c - d >= 2) and G (x ^ 2 >= 1) "
                        "and G (y ^ 3 >= 1) and G (z ^ 2 >= 4)")
    found = templates(phi.operands)
    assert [t.positions for t in found] == [[0, 1], [5, 7]]
    assert [c.numbers for c in found[0].copies] == [(1.0,), (2.0,)]
    assert [[n.name for n in c.names] for c in found[0].copies] == [["a", "b"], ["c", "d"]]


def test_the_batched_program_does_not_grow_with_the_copies():
    def equations(count: int) -> int:
        text = " and ".join(f"G (norm(p{i} - q{i}, r{i}) >= {0.1 * i})" for i in range(count))
        names = [f"{s}{i}" for i in range(count) for s in "pqr"]
        fn = compile_formula(parse_formula(text), names, 1.0, smoothing=10.0, batch=True)
        jaxpr = jax.make_jaxpr(fn)(jnp.zeros((5, len(names))))
        return len(jaxpr.jaxpr.eqns)

    assert equations(3) == equations(30)
    plain = compile_formula(parse_formula("G (p0 >= 0) and G (p1 >= 1) and G (p2 >= 2)"),
                            ["p0", "p1", "p2"], 1.0)
    batched = compile_formula(parse_formula("G (p0 >= 0) and G (p1 >= 1) and G (p2 >= 2)"),
                              ["p0", "p1", "p2"], 1.0, batch=True)
    X = jnp.asarray(np.random.default_rng(0).normal(size=(4, 3)))
    assert float(plain(X)) == float(batched(X))


def test_an_unknown_signal_in_a_copy_is_the_unbatched_error():
    phi = parse_formula("G (a >= 1) and G (zz >= 2)")
    with pytest.raises(Exception, match="unknown signal 'zz'"):
        compile_formula(phi, ["a"], 1.0, batch=True)
    assert isinstance(phi, ast.And)
