"""The piecewise-affine surrogates of box and polygon regions (used by the MIP seed): equal
to the signed distance inside, never below it outside, so outside() through a surrogate never
over-states robustness."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from stlcg_cli.stl import ast
from stlcg_cli.stl.numpy_eval import evaluate
from stlcg_cli.stl.parser import parse_formula
from stlcg_cli.stl.regions import BoxRegion, PolygonRegion

coord = st.floats(-3, 3, allow_nan=False)


def _value(expr: ast.Expr, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    phi = ast.Predicate(expr, ">=", ast.Number(0.0))
    return evaluate(phi, {"px": x, "py": y}, dt=1.0).trace


@given(lo=st.tuples(coord, coord), size=st.tuples(st.floats(0.1, 2), st.floats(0.1, 2)))
def test_box_surrogate_is_exact_inside_and_above_outside(lo, size):
    box = BoxRegion((("px", lo[0], lo[0] + size[0]), ("py", lo[1], lo[1] + size[1])))
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-5, 5, 400), rng.uniform(-5, 5, 400)
    exact = _value(box.signed_distance(), x, y)
    surrogate = _value(box.affine_surrogate(), x, y)
    inside = exact >= 0
    np.testing.assert_allclose(surrogate[inside], exact[inside], atol=1e-12)
    assert np.all(surrogate[~inside] >= exact[~inside] - 1e-12)
    assert np.all(np.sign(surrogate) == np.sign(exact))


def test_polygon_surrogate_is_exact_inside_and_above_outside():
    poly = PolygonRegion(("px", "py"), ((0.0, 0.0), (3.0, 0.0), (4.0, 2.0), (1.0, 3.0)))
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-2, 6, 2000), rng.uniform(-2, 5, 2000)
    exact = _value(poly.signed_distance(), x, y)
    surrogate = _value(poly.affine_surrogate(), x, y)
    inside = exact >= 0
    assert inside.any() and (~inside).any()
    np.testing.assert_allclose(surrogate[inside], exact[inside], atol=1e-12)
    assert np.all(surrogate[~inside] >= exact[~inside] - 1e-12)


def test_desugared_region_tests_carry_their_surrogate():
    regions = {"goal": {"box": {"px": [0, 1], "py": [0, 1]}}}
    phi = parse_formula("inside(goal)", regions=regions)
    assert isinstance(phi, ast.Predicate) and phi.surrogate is not None
    ball = parse_formula("inside(b)", regions={"b": {"ball": {"center": {"px": 0, "py": 0},
                                                              "radius": 1}}})
    assert ball.surrogate is None  # a ball's distance is a norm: no affine surrogate
