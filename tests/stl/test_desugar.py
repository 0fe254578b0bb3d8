"""Quantifier expansion is counted before it is built: bounded work, a located refusal."""

from __future__ import annotations

import time

import pytest

from stlcg_cli.errors import SpecError
from stlcg_cli.limits import EXPANSION_NODES, tree_size
from stlcg_cli.stl.parser import parse_formula

REGIONS = {f"r{i}": {"ball": {"center": {"x": float(i), "y": 0.0}, "radius": 0.5}}
           for i in range(10)}
GROUPS = {"g": [f"r{i}" for i in range(10)]}


def _nested(depth: int, body: str) -> str:
    return "G (" + "".join(f"forall v{d} in g: " for d in range(depth)) + body + ")"


@pytest.mark.parametrize("depth, body", [(5, "inside(v4)"), (10, "inside(v0)"),
                                         (4, "inside(v0) and inside(v1) and inside(v3)")])
def test_nested_quantifiers_past_the_limit_are_refused_quickly_where_they_start(depth, body):
    start = time.perf_counter()
    with pytest.raises(SpecError) as info:
        parse_formula(_nested(depth, body), regions=REGIONS, groups=GROUPS)
    assert time.perf_counter() - start < 5  # five levels used to run past 60 s
    assert "EXPANSION_NODES" in info.value.message
    assert (info.value.line, info.value.column) == (1, 4)


def test_an_expansion_within_the_limit_is_built_and_the_count_is_its_size(monkeypatch):
    import stlcg_cli.limits as limits

    formula = parse_formula("forall r in g: inside(r)", regions=REGIONS, groups=GROUPS)
    size = tree_size(formula)
    assert len(formula.operands) == 10 and size < EXPANSION_NODES
    monkeypatch.setattr(limits, "EXPANSION_NODES", size)
    parse_formula("forall r in g: inside(r)", regions=REGIONS, groups=GROUPS)
    monkeypatch.setattr(limits, "EXPANSION_NODES", size - 1)
    with pytest.raises(SpecError, match="EXPANSION_NODES"):
        parse_formula("forall r in g: inside(r)", regions=REGIONS, groups=GROUPS)


def test_written_formulas_do_not_count_against_the_expansion_limit(monkeypatch):
    import stlcg_cli.limits as limits

    monkeypatch.setattr(limits, "EXPANSION_NODES", 10)
    text = " and ".join(f"x > {i}" for i in range(1000))  # 4,000 nodes, no quantifier
    assert len(parse_formula(text).operands) == 1000
