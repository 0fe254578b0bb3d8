"""Regions and quantifiers: grammar, desugaring, located errors, printer round trip, and the
robustness of inside()/outside() against a brute-force signed distance."""

from __future__ import annotations

import logging
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from lark import Lark, logger

from stlcg_cli.errors import SpecError
from stlcg_cli.stl import ast
from stlcg_cli.stl._grammar import grammar_text
from stlcg_cli.stl.compile import robustness
from stlcg_cli.stl.parser import parse_formula
from stlcg_cli.stl.printer import format_formula
from stlcg_cli.stl.regions import (
    BallRegion,
    BoxRegion,
    HalfspaceRegion,
    PolygonRegion,
    RegionError,
)

REGIONS = {
    "goal": {"box": {"px": [6, 7], "py": [8, 9]}},
    "hazard": {"ball": {"center": {"px": 0, "py": 0}, "radius": 1.0}},
    "wall": {"halfspace": {"normal": {"px": 1, "py": 0}, "offset": 2}},
    "room": {"polygon": {"over": ["px", "py"], "vertices": [[0, 0], [4, 0], [4, 3], [0, 3]]}},
    "k1": {"ball": {"center": {"px": 1, "py": 1}, "radius": 0.5}},
    "k2": {"ball": {"center": {"px": 2, "py": 1}, "radius": 0.5}},
    "d1": {"box": {"px": [1, 2], "py": [3, 4]}},
    "d2": {"box": {"px": [2, 3], "py": [3, 4]}},
}
GROUPS = {
    "obstacles": ["hazard", "wall"],
    "targets": [["goal", "room"], ["hazard"]],
    "keys": ["k1", "k2"],
    "doors": ["d1", "d2"],
    "nested": ["targets", "obstacles"],
    "nothing": [],
}


def parse(text: str) -> ast.Formula:
    return parse_formula(text, regions=REGIONS, groups=GROUPS)


def region_formula(name: str, inside: bool = True) -> ast.Formula:
    return parse(f"{'inside' if inside else 'outside'}({name})")


# ----------------------------------------------------------------------------- grammar


def _conflicts(grammar: str, caplog) -> list[str]:
    """The shift/reduce conflicts lark resolves silently (as shifts) while building a parser."""
    caplog.clear()
    level = logger.level
    logger.setLevel(logging.DEBUG)
    try:
        with caplog.at_level(logging.DEBUG, logger="lark"):
            Lark(grammar, parser="lalr", lexer="basic")
    finally:
        logger.setLevel(level)
    return [r.getMessage() for r in caplog.records if "conflict" in r.getMessage().lower()]


def test_the_grammar_has_no_lalr_conflicts(caplog):
    assert _conflicts(grammar_text(), caplog) == []
    # the check has teeth: an ambiguous grammar's conflict is seen
    assert _conflicts('start: e\ne: e "+" e | "n"', caplog)


def test_forall_is_the_conjunction_over_the_list():
    got = parse("forall o in obstacles: G outside(o)")
    want = parse("G outside(hazard) and G outside(wall)")
    assert got == want
    assert isinstance(got, ast.And) and len(got.operands) == 2


def test_exists_is_the_disjunction_and_nesting_reads_inner_lists():
    got = parse("forall g in targets: exists t in g: F inside(t)")
    want = parse("(F inside(goal) or F inside(room)) and F inside(hazard)")
    assert got == want


def test_a_group_inside_a_group_is_one_item_a_list():
    # nested = [targets, obstacles]: two items, each a list
    got = parse("forall g in nested: exists t in g: true")
    assert got == parse("(true or true) and (true or true)")
    with pytest.raises(SpecError, match="bound to a list of 2 items, not a region"):
        parse("forall g in nested: forall t in g: inside(t)")  # targets' items are lists
    inner = parse("exists g in [obstacles, [goal]]: forall t in g: inside(t)")
    assert inner == parse("inside(hazard) and inside(wall) or inside(goal)")


def test_zip_pairs_keys_and_doors():
    got = parse("forall (k, d) in zip(keys, doors): outside(d) U inside(k)")
    want = parse("(outside(d1) U inside(k1)) and (outside(d2) U inside(k2))")
    assert got == want


def test_literal_lists_and_tuples_unpack():
    assert parse("exists r in [goal, hazard]: inside(r)") == parse("inside(goal) or inside(hazard)")
    assert parse("forall (a, b) in [[goal, wall], [room, hazard]]: inside(a) -> outside(b)") \
        == parse("(inside(goal) -> outside(wall)) and (inside(room) -> outside(hazard))")
    # a single item is the body itself, no one-operand conjunction
    assert parse("forall r in [goal]: inside(r)") == parse("inside(goal)")


@pytest.mark.parametrize("text, want", [
    # the body reaches as far right as possible ...
    ("forall o in obstacles: G outside(o) and x > 0",
     "(G outside(hazard) and x > 0) and (G outside(wall) and x > 0)"),
    ("forall o in obstacles: outside(o) or x > 0",
     "(outside(hazard) or x > 0) and (outside(wall) or x > 0)"),
    # ... and parentheses end it
    ("(forall o in obstacles: G outside(o)) and x > 0",
     "G outside(hazard) and G outside(wall) and x > 0"),
    # after and / or / implies / until / not / F it is the last operand
    ("x > 0 and forall o in obstacles: G outside(o)",
     "x > 0 and G outside(hazard) and G outside(wall)"),
    ("x > 0 or exists o in obstacles: inside(o)", "x > 0 or inside(hazard) or inside(wall)"),
    ("x > 0 -> forall o in obstacles: outside(o)",
     "x > 0 -> outside(hazard) and outside(wall)"),
    ("x > 0 U forall o in obstacles: outside(o)",
     "x > 0 U (outside(hazard) and outside(wall))"),
    ("not exists o in obstacles: inside(o)", "not (inside(hazard) or inside(wall))"),
    ("F[0, 2] forall o in obstacles: outside(o)", "F[0, 2] (outside(hazard) and outside(wall))"),
    ("x > 0 iff forall o in obstacles: outside(o)",
     "x > 0 iff outside(hazard) and outside(wall)"),
])
def test_scope_of_the_quantifier_body(text, want):
    assert parse(text) == parse(want)


def test_named_formula_references_survive_inside_bodies():
    reach = parse_formula("F x > 1")
    got = parse_formula("forall o in obstacles: reach and G outside(o)", {"reach": reach},
                        regions=REGIONS, groups=GROUPS)
    assert got == parse_formula("reach and G outside(hazard) and reach and G outside(wall)",
                                {"reach": reach}, regions=REGIONS)


def test_spans_point_at_the_source_text():
    text = "F inside(goal) and forall o in obstacles: G outside(o)"
    f = parse(text)
    first = f.operands[0].operand  # the predicate inside(goal)
    assert text[first.span.start:first.span.end] == "inside(goal)"
    assert first.left.span == first.span  # the distance expression too
    last = f.operands[2].operand
    assert text[last.span.start:last.span.end] == "outside(o)"


def test_inside_and_outside_stay_usable_as_signal_names():
    assert parse_formula("inside > 0 and outside < 1") == ast.And((
        ast.Predicate(ast.Name("inside"), ">", ast.Number(0.0)),
        ast.Predicate(ast.Name("outside"), "<", ast.Number(1.0)),
    ))


# ----------------------------------------------------------------------------- errors


@pytest.mark.parametrize("text, message, column", [
    ("inside(gaol)", "unknown region 'gaol' (did you mean 'goal'?)", 8),
    ("F inside(obstacles)", "'obstacles' is a group, not a region", 10),
    ("forall o in obstacle: G outside(o)", "unknown group 'obstacle' (did you mean "
     "'obstacles'?)", 13),
    ("forall o in nothing: G outside(o)", "quantifier over an empty list", 13),
    ("forall o in []: G outside(o)", "quantifier over an empty list", 13),
    ("forall o in goal: inside(o)", "'goal' is a region, not a list", 13),
    ("forall o in obstacles: o", "'o' is a quantified variable", 24),
    ("forall (a, b) in obstacles: inside(a)", "cannot unpack a region into the 2", 8),
    ("forall (a, a) in obstacles: inside(a)", "bound twice", 12),
    ("forall p in zip(keys, obstacles, [goal]): inside(p)", "equal length", 13),
    ("forall p in zap(keys, doors): inside(p)", "unknown list function 'zap' (did you mean "
     "'zip'?)", 13),
    ("forall goal in keys: inside(goal)", "hides a region", 8),
    ("forall o in keys: forall o in doors: inside(o)", "hides a variable of an enclosing", 26),
    ("inside(goal, room)", "'room' is not an agent: this mission has none", 14),
    ("inside(goal, room, hall)", "inside() takes one region", 1),
    ("inside(px + 1)", "inside() takes one region", 8),
    ("inside(goal) + 1 > 0", "not a formula: inside() is a formula", 1),
    ("forall o in obstacles G outside(o)", "unexpected 'G'; expected '(', ')', ',', ':'", 23),
    ("forall o obstacles: G outside(o)", "unexpected 'obstacles'; expected ',', 'in'", 10),
])
def test_located_errors(text, message, column):
    with pytest.raises(SpecError) as err:
        parse(text)
    assert message in err.value.message
    assert err.value.line == 1 and err.value.column == column


def test_without_regions_a_region_is_unknown():
    with pytest.raises(SpecError, match=r"unknown region 'goal'; regions: none are defined"):
        parse_formula("inside(goal)")
    with pytest.raises(SpecError, match=r"unknown group 'obstacles'"):
        parse_formula("forall o in obstacles: outside(o)")


def test_bad_groups_in_the_api():
    with pytest.raises(SpecError, match=r"group 'g'\[1\]: unknown region or group 'gaol'"):
        parse_formula("true", regions=REGIONS, groups={"g": ["goal", "gaol"]})
    with pytest.raises(SpecError, match="contain themselves: a -> b -> a"):
        parse_formula("true", regions=REGIONS, groups={"a": ["b"], "b": ["a"]})
    with pytest.raises(SpecError, match="both a region and a group"):
        parse_formula("true", regions=REGIONS, groups={"goal": ["room"]})
    with pytest.raises(SpecError, match="region 'r': a ball's radius must be a positive"):
        parse_formula("true", regions={"r": {"ball": {"center": {"x": 0}, "radius": -1}}})


@pytest.mark.parametrize("make, field, message", [
    (lambda: BallRegion((("x", 0.0),), -1.0), ("radius",), "positive"),
    (lambda: BallRegion((("x", 0.0),), 0.0), ("radius",), "positive"),
    (lambda: BoxRegion((("x", 1.0, 0.0),)), ("x",), "lo > hi"),
    (lambda: HalfspaceRegion((("x", 0.0), ("y", 0.0)), 1.0), ("normal",), "not be zero"),
    (lambda: PolygonRegion(("x", "y"), ((0, 0), (1, 0))), ("vertices",), "at least 3"),
    (lambda: PolygonRegion(("x", "y", "z"), ((0, 0), (1, 0), (0, 1))), ("over",), "2 quant"),
    (lambda: PolygonRegion(("x", "y"), ((0, 0), (2, 0), (1, 0.2), (2, 2), (0, 2))),
     ("vertices", 2), "not convex"),
    (lambda: PolygonRegion(("x", "y"), ((0, 0), (1, 0), (2, 0))), ("vertices", 0),
     "doubles back"),
    (lambda: PolygonRegion(("x", "y"), ((0, 0), (1, 0), (1, 0), (0, 1))), ("vertices", 2),
     "coincide"),
    (lambda: PolygonRegion(("x", "y"), ((0, 0), (1, 0, 5), (0, 1))), ("vertices", 1),
     "2 coordinates"),
    (lambda: PolygonRegion(("x", "y"), tuple(
        (math.cos(4 * math.pi * k / 5), math.sin(4 * math.pi * k / 5)) for k in range(5))),
     ("vertices",), "crosses itself"),
])
def test_invalid_regions(make, field, message):
    with pytest.raises(RegionError) as err:
        make()
    assert err.value.field == field
    assert message in err.value.message


# ----------------------------------------------------------------------------- printer


@pytest.mark.parametrize("text", [
    "inside(goal) and outside(hazard) and inside(wall) and outside(room)",
    "forall (k, d) in zip(keys, doors): outside(d) U inside(k)",
    "forall g in targets: exists t in g: F[0, 3] inside(t)",
    "x > 0 and forall o in obstacles: G outside(o) or inside(goal)",
])
def test_the_printed_desugared_form_reparses_to_the_same_formula(text):
    formula = parse(text)
    printed = format_formula(formula)
    assert parse_formula(printed) == formula
    assert "inside" not in printed and "forall" not in printed


# ----------------------------------------------------------------------------- semantics


def _segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from each point to a dense sampling of the segment [a, b] (brute force)."""
    samples = a + np.linspace(0.0, 1.0, 4001)[:, None] * (b - a)
    return np.min(np.linalg.norm(points[:, None, :] - samples[None], axis=-1), axis=1)


def _inside_convex(points: np.ndarray, verts: np.ndarray) -> np.ndarray:
    """Whether each point lies in the convex polygon (same side of every edge)."""
    n = len(verts)
    sides = []
    for j in range(n):
        a, b = verts[j], verts[(j + 1) % n]
        sides.append((b[0] - a[0]) * (points[:, 1] - a[1]) - (b[1] - a[1]) * (points[:, 0] - a[0]))
    sides = np.array(sides)
    return np.all(sides >= 0, axis=0) | np.all(sides <= 0, axis=0)


def _brute_polygon(points: np.ndarray, verts: np.ndarray) -> np.ndarray:
    n = len(verts)
    dist = np.min([_segment_distance(points, verts[j], verts[(j + 1) % n]) for j in range(n)],
                  axis=0)
    return np.where(_inside_convex(points, verts), dist, -dist)


def _brute_box(points: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    corners = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
    dist = np.min([_segment_distance(points, corners[j], corners[(j + 1) % 4])
                   for j in range(4)], axis=0)
    inside = np.all((points >= lo) & (points <= hi), axis=1)
    return np.where(inside, dist, -dist)


def _brute_ball(points: np.ndarray, c: np.ndarray, r: float) -> np.ndarray:
    angles = np.linspace(0, 2 * np.pi, 20001)
    circle = c + r * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    dist = np.min(np.linalg.norm(points[:, None] - circle[None], axis=-1), axis=1)
    return np.where(np.linalg.norm(points - c, axis=1) <= r, dist, -dist)


def _robustness(region, points: np.ndarray, inside: bool = True) -> np.ndarray:
    f = parse_formula(f"{'inside' if inside else 'outside'}(r)", regions={"r": region})
    return np.asarray(robustness(f, {"x": points[:, 0], "y": points[:, 1]}, 1.0, at="all"))


coordinate = st.floats(-3, 3, allow_nan=False).map(lambda v: round(v, 3))
TOL = 2e-3  # the sampling's resolution


@settings(max_examples=25)
@given(st.tuples(coordinate, coordinate, coordinate, coordinate), st.integers(0, 2**31))
def test_box_distance_matches_brute_force(corners, seed):
    x0, x1, y0, y1 = corners
    lo = np.array([min(x0, x1), min(y0, y1)])
    hi = np.array([max(x0, x1), max(y0, y1)]) + 0.05
    region = BoxRegion((("x", lo[0], hi[0]), ("y", lo[1], hi[1])))
    points = np.random.default_rng(seed).uniform(-5, 5, (40, 2))
    got = _robustness(region, points)
    want = _brute_box(points, lo, hi)
    np.testing.assert_allclose(got, want, atol=TOL)
    np.testing.assert_allclose(_robustness(region, points, inside=False), -got, atol=1e-12)


@settings(max_examples=20)
@given(coordinate, coordinate, st.floats(0.05, 3), st.integers(0, 2**31))
def test_ball_distance_matches_brute_force(cx, cy, r, seed):
    region = BallRegion((("x", cx), ("y", cy)), r)
    points = np.random.default_rng(seed).uniform(-5, 5, (40, 2))
    np.testing.assert_allclose(_robustness(region, points),
                               _brute_ball(points, np.array([cx, cy]), r), atol=TOL)


@settings(max_examples=20)
@given(coordinate, coordinate, coordinate, st.integers(0, 2**31))
def test_halfspace_distance_matches_brute_force(nx, ny, offset, seed):
    if nx == 0 and ny == 0:
        nx = 1.0
    region = HalfspaceRegion((("x", nx), ("y", ny)), offset)
    points = np.random.default_rng(seed).uniform(-5, 5, (40, 2))
    n = np.array([nx, ny])
    # the boundary line n . p = offset, sampled densely around the points' projections
    foot = offset * n / (n @ n)
    direction = np.array([-ny, nx]) / np.linalg.norm(n)
    along = foot + np.linspace(-20, 20, 40001)[:, None] * direction
    dist = np.min(np.linalg.norm(points[:, None] - along[None], axis=-1), axis=1)
    want = np.where(points @ n <= offset, dist, -dist)
    np.testing.assert_allclose(_robustness(region, points), want, atol=TOL)


@st.composite
def convex_polygons(draw):
    """A random convex polygon: the convex hull of random points (monotone chain)."""
    k = draw(st.integers(3, 9))
    pts = np.array(draw(st.lists(st.tuples(coordinate, coordinate), min_size=k, max_size=k)))
    hull = _hull(pts)
    if len(hull) < 3 or abs(_area(hull)) < 0.05:
        hull = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    if draw(st.booleans()):
        hull = hull[::-1]  # either orientation
    return hull


def _area(v: np.ndarray) -> float:
    return 0.5 * float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))


def _hull(pts: np.ndarray) -> np.ndarray:
    pts = sorted(set(map(tuple, pts)))
    if len(pts) < 3:
        return np.array(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 1e-9:
            lower.pop()
        lower.append(p)
    upper: list = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 1e-9:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1], dtype=float)


@settings(max_examples=25)
@given(convex_polygons(), st.integers(0, 2**31))
def test_polygon_distance_matches_brute_force(verts, seed):
    region = PolygonRegion(("x", "y"), tuple(map(tuple, verts)))
    rng = np.random.default_rng(seed)
    points = np.concatenate([rng.uniform(-5, 5, (30, 2)),
                             verts[rng.integers(0, len(verts), 10)] + rng.normal(0, 0.3, (10, 2))])
    got = _robustness(region, points)
    np.testing.assert_allclose(got, _brute_polygon(points, verts), atol=TOL)
    np.testing.assert_allclose(_robustness(region, points, inside=False), -got, atol=1e-12)


def test_the_edge_half_plane_bound_would_fail_near_a_vertex():
    # the test above has teeth: max over edges of the half-plane distance is not the distance
    verts = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    p = np.array([[2.0, 2.0]])
    region = PolygonRegion(("x", "y"), tuple(map(tuple, verts)))
    assert _robustness(region, p)[0] == pytest.approx(-math.sqrt(2), abs=1e-12)
    assert _brute_polygon(p, verts)[0] == pytest.approx(-math.sqrt(2), abs=TOL)


def test_ball_in_three_dimensions_and_box_in_one():
    ball = BallRegion((("x", 1.0), ("y", 0.0), ("z", -1.0)), 2.0)
    f = parse_formula("inside(b)", regions={"b": ball})
    rng = np.random.default_rng(0)
    pts = rng.uniform(-4, 4, (20, 3))
    got = robustness(f, {"x": pts[:, 0], "y": pts[:, 1], "z": pts[:, 2]}, 1.0, at="all")
    np.testing.assert_allclose(got, 2.0 - np.linalg.norm(pts - [1, 0, -1], axis=1), atol=1e-12)
    box = BoxRegion((("x", -1.0, 2.0),))
    f = parse_formula("outside(b)", regions={"b": box})
    xs = np.linspace(-3, 4, 15)
    want = -np.minimum(xs + 1, 2 - xs)  # 1-D: the signed distance to the nearer end
    np.testing.assert_allclose(robustness(f, {"x": xs}, 1.0, at="all"), want, atol=1e-12)
