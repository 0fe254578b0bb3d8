"""The regions: and groups: sections of mission files: what they hold, and every mistake a
SpecError at the right line and column (lines as the comments under ``BASE`` give)."""

from __future__ import annotations

import numpy as np
import pytest

from stlcg_cli.errors import SpecError
from stlcg_cli.mission.loader import parse_mission
from stlcg_cli.mission.simulate import robustness_fn
from stlcg_cli.stl.parser import parse_formula
from stlcg_cli.stl.regions import BallRegion, BoxRegion, HalfspaceRegion, PolygonRegion

BASE = """\
name: demo
dynamics: {model: double-integrator-2d}
time: {horizon: 2.0, dt: 0.5}
signals:
  speed: "norm(vx, vy)"
regions:
  goal: {box: {px: [6, 7], py: [8, 9]}}
  hazard: {ball: {center: {px: 0, py: 0}, radius: 1.0}}
  wall: {halfspace: {normal: {px: 1, py: 0}, offset: 2}}
  room: {polygon: {over: [px, py], vertices: [[0, 0], [4, 0], [4, 3], [0, 3]]}}
  slow: {ball: {center: {speed: 0}, radius: 0.5}}
groups:
  obstacles: [hazard, wall]
  targets: [[goal, room], [hazard]]
  all: [obstacles, targets]
formulas:
  avoid: "forall o in obstacles: G outside(o)"
spec: "avoid and (forall g in targets: exists t in g: F inside(t)) and G inside(slow)"
design:
  kind: tracking
  bounds: [-10, 10]
"""
# line  6 regions    8 hazard   10 room    12 groups      14 targets   16 formulas   18 spec
# line  7 goal       9 wall     11 slow    13 obstacles   15 all       17 avoid


def variant(old: str, new: str) -> str:
    assert BASE.count(old) == 1, old
    return BASE.replace(old, new)


def assert_error(text: str, line: int, column: int, *fragments: str) -> SpecError:
    with pytest.raises(SpecError) as info:
        parse_mission(text, "m.yaml")
    err = info.value
    assert (err.line, err.column) == (line, column), str(err)
    for fragment in fragments:
        assert fragment in err.message, err.message
    assert str(err).startswith(f"m.yaml:{line}:{column}: ")
    return err


def test_regions_and_groups_are_read():
    m = parse_mission(BASE, "m.yaml")
    assert m.regions == {
        "goal": BoxRegion((("px", 6.0, 7.0), ("py", 8.0, 9.0))),
        "hazard": BallRegion((("px", 0.0), ("py", 0.0)), 1.0),
        "wall": HalfspaceRegion((("px", 1.0), ("py", 0.0)), 2.0),
        "room": PolygonRegion(("px", "py"), ((0, 0), (4, 0), (4, 3), (0, 3))),
        "slow": BallRegion((("speed", 0.0),), 0.5),
    }
    assert m.groups["all"] == (("hazard", "wall"), (("goal", "room"), ("hazard",)))
    tables = {"regions": m.regions, "groups": m.groups}
    assert m.formulas["avoid"] == parse_formula("G outside(hazard) and G outside(wall)",
                                                **tables)
    want = parse_formula(
        "avoid and (F inside(goal) or F inside(room)) and F inside(hazard) and G inside(slow)",
        {"avoid": m.formulas["avoid"]}, **tables)
    assert m.spec == want


def test_a_region_over_a_derived_signal_plans_like_any_predicate():
    m = parse_mission(BASE.replace('spec: "avoid and', 'spec: "G inside(slow) or avoid and'),
                      "m.yaml")
    rho = robustness_fn(m)
    theta = {k: np.zeros_like(v) for k, v in m.design.init.items()}
    assert np.isfinite(float(rho(theta, np.zeros(0))))


@pytest.mark.parametrize("old, new, line, column, fragments", [
    ("radius: 1.0", "radius: -1.0", 8, 51, ("regions.hazard.ball", "radius must be a positive",
                                              "-1")),
    ("radius: 0.5", "radius: 0", 11, 45, ("radius must be a positive",)),
    ("center: {px: 0, py: 0}", "center: {px: 0, pyy: 0}", 8, 35,
     ("unknown name 'pyy' in regions.hazard.ball (did you mean 'py'?)",)),
    ("px: [6, 7]", "px: [7, 6]", 7, 20, ("regions.goal.box.px", "empty: lo > hi")),
    ("[[0, 0], [4, 0], [4, 3], [0, 3]]", "[[0, 0], [4, 0], [2, 1], [4, 3], [0, 3]]", 10, 63,
     ("not convex", "vertex 2 (2, 1)")),
    ("[[0, 0], [4, 0], [4, 3], [0, 3]]", "[[0, 0], [4, 0, 1], [4, 3], [0, 3]]", 10, 55,
     ("vertex 1 must have 2 coordinates",)),
    ("[[0, 0], [4, 0], [4, 3], [0, 3]]", "[[0, 0], [4, 0]]", 10, 46, ("at least 3 vertices",)),
    ("over: [px, py]", "over: [px]", 10, 26, ("must name 2 quantities",)),
    ("normal: {px: 1, py: 0}", "normal: {px: 0, py: 0}", 9, 30, ("normal must not be zero",)),
    ("{box: {px: [6, 7], py: [8, 9]}}", "{bx: {px: [6, 7]}}", 7, 10,
     ("unknown key 'bx' in regions.goal (did you mean 'box'?)",)),
    ("{box: {px: [6, 7], py: [8, 9]}}", "{}", 7, 9, ("must be exactly one of box, ball",)),
    ("  goal: {box", "  2goal: {box", 7, 3, ("not a valid name",)),
    ("obstacles: [hazard, wall]", "obstacles: [hazard, wal]", 13, 23,
     ("groups.obstacles[1]: unknown region or group 'wal' (did you mean 'wall'?)",)),
    ("targets: [[goal, room], [hazard]]", "targets: [[goal, rom], [hazard]]", 14, 20,
     ("groups.targets[0][1]", "'rom' (did you mean 'room'?)")),
    ("all: [obstacles, targets]", "all: [obstacles, all]", 15, 20, ("contain themselves",)),
    ("obstacles: [hazard, wall]", "obstacles: []", 17, 23, ("quantifier over an empty list",)),
    ("G outside(o)", "G outside(obstacle)", 17, 44,
     ("unknown region 'obstacle'", "regions: goal, hazard, wall, room, slow")),
    ("forall o in obstacles", "forall o in obstacle", 17, 23,
     ("unknown group 'obstacle' (did you mean 'obstacles'?)",)),
    ("G inside(slow)", "G inside(slw)", 18, 81, ("unknown region 'slw' (did you mean 'slow'?)",)),
    ("G inside(slow)", "G inside(obstacles)", 18, 81, ("'obstacles' is a group, not a region",)),
])
def test_located_errors(old, new, line, column, fragments):
    assert_error(variant(old, new), line, column, *fragments)


def test_regions_are_optional_and_unknown_without_them():
    text = variant('spec: "avoid and (forall g in targets: exists t in g: F inside(t)) and '
                   'G inside(slow)"', 'spec: "F inside(goal)"')
    start = text.index("regions:")
    end = text.index("formulas:")
    bare = text[:start] + 'formulas:\n  avoid: "G px > 0"\n' + text[end + len(
        'formulas:\n  avoid: "forall o in obstacles: G outside(o)"\n'):]
    assert_error(bare, 8, 17, "unknown region 'goal'; regions: none are defined")
