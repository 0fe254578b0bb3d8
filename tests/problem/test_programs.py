"""Compiled programs kept for the process: built once per (owner, key), never shared across
owners, and a second plan of the same mission retraces and recompiles nothing."""

from __future__ import annotations

import numpy as np
import pytest

import stlcg_cli.planning._ahead as ahead_mod
import stlcg_cli.planning._run as run_mod
from stlcg_cli.mission.loader import parse_mission
from stlcg_cli.planning import plan, settings_for
from stlcg_cli.problem import _programs as programs
from tests.helpers import SMALL

FAST = {"max_rounds": 2, "inner_iterations": 20, "adversary_budget": 16,
        "adversary_restarts": 1, "adversary_iterations": 2}


def test_kept_builds_once_per_owner_and_key():
    programs.forget()
    a, b = object(), object()
    calls: list[str] = []

    def build(tag: str):
        return lambda: calls.append(tag) or tag

    assert programs.kept(a, ("k",), build("a")) == "a"
    assert programs.kept(a, ("k",), build("again")) == "a"  # kept
    assert programs.kept(b, ("k",), build("b")) == "b"  # another owner: its own entry
    assert programs.kept(a, ("other",), build("a2")) == "a2"  # another key
    assert calls == ["a", "b", "a2"]


def test_the_cache_is_bounded(monkeypatch):
    programs.forget()
    monkeypatch.setattr(programs, "LIMIT", 2)
    owners = [object() for _ in range(3)]
    for i, owner in enumerate(owners):
        programs.kept(owner, ("k",), lambda i=i: i)
    built: list[int] = []
    programs.kept(owners[0], ("k",), lambda: built.append(0) or 0)  # dropped: rebuilt
    assert built == [0]


def test_a_second_plan_of_the_same_mission_compiles_nothing(monkeypatch):
    programs.forget()
    mission = parse_mission(SMALL, "small.yaml")
    settings = settings_for(mission, FAST)
    made: list[str] = []
    real_optimizer = ahead_mod.make_theta_optimizer
    real_problem = run_mod.make_problem

    def count_optimizer(*args, **kwargs):
        made.append("optimizer")
        return real_optimizer(*args, **kwargs)

    def count_problem(*args, **kwargs):
        made.append("problem")
        return real_problem(*args, **kwargs)

    monkeypatch.setattr(ahead_mod, "make_theta_optimizer", count_optimizer)
    monkeypatch.setattr(run_mod, "make_problem", count_problem)
    first = plan(mission, settings, 3)
    second = plan(mission, settings, 3)
    assert made == ["problem", "optimizer"]
    # the kept programs give the same plan, bit for bit
    for key in first.theta:
        np.testing.assert_array_equal(first.theta[key], second.theta[key])
    assert second.worst.rho == first.worst.rho
    # a different mission object (even from the same text) gets its own programs
    plan(parse_mission(SMALL, "small.yaml"), settings, 3)
    assert made == ["problem", "optimizer", "problem", "optimizer"]


@pytest.fixture(autouse=True)
def _clean():
    yield
    programs.forget()
