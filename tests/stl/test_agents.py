"""Agents in the language: qualified names, quantifiers over groups of agents, the pairwise
form ``forall a, b in L`` and ``dist``, checked against brute-force NumPy evaluations; regions
tested per agent; located errors."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from stlcg_cli.errors import SpecError
from stlcg_cli.stl import ast
from stlcg_cli.stl.agents import AgentInfo, default_position
from stlcg_cli.stl.evaluate import robustness
from stlcg_cli.stl.parser import parse_formula
from stlcg_cli.stl.printer import format_formula

LOCAL = ("px", "py", "vx", "vy")


def agents(n: int) -> dict[str, AgentInfo]:
    return {f"r{i}": AgentInfo(f"r{i}", LOCAL, ("px", "py"), "double-integrator-2d")
            for i in range(1, n + 1)}


def traces(n: int, steps: int, seed: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {f"r{i}.{q}": rng.uniform(-2, 2, steps) for i in range(1, n + 1) for q in LOCAL}


def parse(text: str, n: int = 4, **tables: object) -> ast.Formula:
    groups = {"robots": [f"r{i}" for i in range(1, n + 1)], **tables.pop("groups", {})}
    return parse_formula(text, groups=groups, agents=agents(n), **tables)


def positions(signals: dict[str, np.ndarray], i: int) -> np.ndarray:
    return np.stack([signals[f"r{i}.px"], signals[f"r{i}.py"]], axis=1)


@pytest.mark.parametrize("n", [2, 3, 5])
@pytest.mark.parametrize("seed", [0, 1])
def test_pairwise_separation_is_the_min_over_unordered_pairs(n, seed):
    signals = traces(n, 7, seed)
    formula = parse("forall a, b in robots: G (dist(a, b) >= 0.5)", n)
    pairs = list(itertools.combinations(range(1, n + 1), 2))
    operands = formula.operands if isinstance(formula, ast.And) else (formula,)
    assert len(operands) == len(pairs)
    want = min(float(np.min(np.linalg.norm(positions(signals, i) - positions(signals, j),
                                            axis=1) - 0.5)) for i, j in pairs)
    assert robustness(formula, signals, 1.0) == pytest.approx(want, abs=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_exists_over_pairs_is_the_max(seed):
    signals = traces(4, 6, seed)
    got = robustness(parse("exists a, b in robots: F (dist(a, b) <= 1)"), signals, 1.0)
    want = max(float(np.max(1 - np.linalg.norm(positions(signals, i) - positions(signals, j),
                                               axis=1)))
               for i, j in itertools.combinations(range(1, 5), 2))
    assert got == pytest.approx(want, abs=1e-12)


def test_three_variables_range_over_triples():
    formula = parse("forall a, b, c in robots: G (a.px + b.px + c.px <= 10)", 5)
    assert len(formula.operands) == 10  # C(5, 3)
    signals = traces(5, 4, 3)
    want = min(float(np.min(10 - sum(signals[f"r{i}.px"] for i in triple)))
               for triple in itertools.combinations(range(1, 6), 3))
    assert robustness(formula, signals, 1.0) == pytest.approx(want, abs=1e-12)


def test_too_few_items_for_a_choice_is_true_for_forall_and_false_for_exists():
    assert parse("forall a, b in [r1]: G dist(a, b) >= 1", 1) == ast.Constant(True)
    assert parse("exists a, b in [r1]: G dist(a, b) >= 1", 1) == ast.Constant(False)


@pytest.mark.parametrize("seed", [0, 1])
def test_agent_quantifiers_and_regions_tested_per_agent(seed):
    regions = {"goal": {"ball": {"center": {"px": 1, "py": -1}, "radius": 0.5}},
               "g1": {"box": {"px": [0, 1], "py": [0, 1]}},
               "g2": {"box": {"px": [-1, 0], "py": [0, 1]}}}
    signals = traces(2, 5, seed)
    dist_goal = {i: 0.5 - np.linalg.norm(positions(signals, i) - [1, -1], axis=1)
                 for i in (1, 2)}
    exists = parse("exists a in robots: F inside(goal)", 2, regions=regions)
    assert robustness(exists, signals, 1.0) == pytest.approx(
        max(float(np.max(dist_goal[i])) for i in (1, 2)), abs=1e-12)
    forall = parse("forall a in robots: G outside(goal)", 2, regions=regions)
    assert robustness(forall, signals, 1.0) == pytest.approx(
        min(float(np.min(-dist_goal[i])) for i in (1, 2)), abs=1e-12)
    named = parse("inside(goal, r2)", 2, regions=regions)
    assert robustness(named, signals, 1.0) == pytest.approx(float(dist_goal[2][0]), abs=1e-12)
    # each agent its own region: zip a group of agents with a group of regions
    zipped = parse("forall (a, g) in zip(robots, goals): F inside(g)", 2, regions=regions,
                   groups={"goals": ["g1", "g2"]})
    assert zipped == parse("F inside(g1, r1) and F inside(g2, r2)", 2, regions=regions)


def test_qualified_names_and_variables_address_an_agents_quantities():
    assert parse("forall a in robots: G (a.vx <= 1)", 2) == parse(
        "G (r1.vx <= 1) and G (r2.vx <= 1)", 2)
    assert format_formula(parse("dist(r1, r2) >= 0.5", 2)) == \
        "norm(r1.px - r2.px, r1.py - r2.py) >= 0.5"
    one_dimensional = {"r1": AgentInfo("r1", ("p",), ("p",)), "r2": AgentInfo("r2", ("p",), ("p",))}
    assert format_formula(parse_formula("dist(r1, r2) >= 1", agents=one_dimensional)) == \
        "abs(r1.p - r2.p) >= 1"
    # a qualified name prints and parses back
    phi = parse("F (r1.px >= 2) and G (r2.vy < 0)", 2)
    assert parse(format_formula(phi), 2) == phi


def test_without_agents_a_qualified_name_is_an_ordinary_signal():
    phi = parse_formula("F (r1.px > 0)")
    assert robustness(phi, {"r1.px": np.array([-1.0, 2.0])}, 1.0) == 2.0


def test_default_position():
    assert default_position(("px", "py", "vx", "vy")) == ("px", "py")
    assert default_position(("x", "y", "heading")) == ("x", "y")
    assert default_position(("q",)) == ()


@pytest.mark.parametrize(("text", "message", "column"), [
    ("forall a, b in robots: inside(goal)", "the innermost quantifier binds 2 agents", 24),
    ("inside(goal)", "no quantifier binds an agent here", 1),
    ("F r9.px > 0", "unknown agent 'r9'", 3),
    ("forall a in robots: a.pz > 0", "agent 'r1' (double-integrator-2d) has no 'pz'", 21),
    ("forall (a, b) in robots: dist(a, b) > 0", "write forall a, b in ... (no parentheses)", 8),
    ("dist(r1, r1) > 0", "to itself", 1),
    ("forall g in goals: g.px > 0", "'g' is bound to region 'goal', not an agent", 20),
    ("r1 > 0", "'r1' is an agent, not a signal", 1),
    ("forall a in robots: inside(a)", "bound to agent 'r1', not a region", 28),
    ("inside(r1)", "'r1' is an agent, not a region", 8),
    ("inside(wall, r1)", "not over an agent's own quantities", 14),
    ("forall r1 in robots: F r1.px > 0", "hides an agent", 8),
    ("forall a in r1: F a.px > 0", "'r1' is an agent, not a list", 13),
    ("dist(r1.px, r2) > 0", "dist() takes 2 agents by name", 6),
    ("dist(r1) > 0", "dist() takes 2 agents, got 1", 1),
    ("forall a.b in robots: F a.px > 0", "a quantified variable is a plain name", 8),
    ("inside(goal, r1.px)", "the second argument of inside() is an agent", 14),
])
def test_located_errors(text, message, column):
    regions = {"goal": {"box": {"px": [0, 1], "py": [0, 1]}},
               "wall": {"box": {"r1.px": [0, 1]}}}
    with pytest.raises(SpecError) as err:
        parse(text, 2, regions=regions, groups={"goals": ["goal"]})
    assert message in err.value.message
    assert err.value.column == column


def test_dist_needs_agents():
    with pytest.raises(SpecError, match="this mission has none"):
        parse_formula("G dist(r1, r2) >= 1")
    no_position = {"r1": AgentInfo("r1", ("q",)), "r2": AgentInfo("r2", ("q",))}
    with pytest.raises(SpecError, match="has no position for dist"):
        parse_formula("G dist(r1, r2) >= 1", agents=no_position)
    mixed = {"r1": AgentInfo("r1", ("px", "py"), ("px", "py")),
             "r2": AgentInfo("r2", ("p",), ("p",))}
    with pytest.raises(SpecError, match="positions of one dimension"):
        parse_formula("G dist(r1, r2) >= 1", agents=mixed)


def test_groups_may_list_agents_but_not_be_named_like_one():
    with pytest.raises(SpecError, match="both an agent and a group"):
        parse_formula("true", groups={"r1": ["r2"]}, agents=agents(2))
    with pytest.raises(SpecError, match="unknown region, agent or group 'r3'"):
        parse_formula("true", groups={"robots": ["r1", "r3"]}, agents=agents(2))
