"""cg's second chance: the global search, skipped by its gate, runs after half the rounds only
when the plan is not robust AND the worst case stopped improving."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import stlcg_cli.planning._ahead as ahead_mod
import stlcg_cli.planning._second_chance as second_mod
from stlcg_cli.mission.loader import parse_mission
from stlcg_cli.planning import plan, settings_for
from stlcg_cli.problem import Falsifier
from tests.helpers import SMALL

FAST = {"max_rounds": 6, "adversary_budget": 16,
        "adversary_restarts": 1, "adversary_iterations": 2}


def _scripted(monkeypatch, rhos):
    """The falsifier reports the given worst robustness round by round (never robust); the
    search records when it runs."""
    rounds = iter(rhos)
    original = Falsifier.__call__

    def fake(self, theta, rng, extra=None):
        real = original(self, theta, rng, extra)
        return dataclasses.replace(real, rho=float(next(rounds)))

    monkeypatch.setattr(Falsifier, "__call__", fake)
    calls = []
    real_search = second_mod.search_start

    def search(problem, settings, *args, **kwargs):
        calls.append(settings.mode)
        return real_search(problem, settings, *args, **kwargs)

    monkeypatch.setattr(ahead_mod, "search_start", search)
    monkeypatch.setattr(second_mod, "search_start", search)
    return calls


@pytest.fixture(scope="module")
def mission():
    return parse_mission(SMALL, "small.yaml")


def test_a_stalled_loop_gets_the_search_once(mission, monkeypatch):
    # rounds 1-4, the adversary on the search's winner (-0.2: better, adopted), rounds 5-6
    calls = _scripted(monkeypatch, [-0.5, -0.4, -0.3, -0.3, -0.2, -0.3, -0.3])
    result = plan(mission, settings_for(mission, FAST), 0)
    # the gate passed (the nominal local optimum holds), then the search once, at round 4:
    # the first round without improvement
    assert calls == ["auto", "always"]
    assert result.search is not None and "after round 4" in result.search.reason
    note = next(n for n in result.notes if "round 4: not robust yet; the global search ran" in n)
    assert "adopted: worst case -0.2 against -0.3" in note
    assert len(result.history) == 6


def test_the_search_winner_must_beat_the_current_design_under_the_adversary(
        mission, monkeypatch):
    # the winner's worst case (-0.45) is worse than the current design's (-0.3): kept
    calls = _scripted(monkeypatch, [-0.5, -0.4, -0.3, -0.3, -0.45, -0.3, -0.3])
    result = plan(mission, settings_for(mission, FAST), 0)
    assert calls == ["auto", "always"]
    note = next(n for n in result.notes if "global search ran" in n)
    assert "kept the current design: the winner's worst case -0.45 is no better than -0.3" in note
    assert len(result.history) == 6


def test_an_improving_loop_is_left_alone(mission, monkeypatch):
    calls = _scripted(monkeypatch, list(np.linspace(-0.5, -0.01, 6)))
    result = plan(mission, settings_for(mission, FAST), 0)
    assert calls == ["auto"]
    assert not any("global search ran" in n for n in result.notes)


@pytest.mark.parametrize(("before", "now", "expected"), [
    (None, (-0.3, 0.5), False),            # the first round has nothing to compare with
    ((-0.3, 0.50), (-0.3, 0.51), True),    # narrow passage: both flat (objective up)
    ((-2.0, 0.296), (-2.0, 0.282), False),  # mission 2: worst flat, objective -4.7 %
    ((-0.5, 0.5), (-0.4, 0.5), False),     # the worst case improved
    ((-0.3, 0.500), (-0.3, 0.496), True),  # objective -0.8 %: within the 1 % tolerance
])
def test_has_stalled_needs_both_score_and_objective_flat(before, now, expected):
    assert second_mod.has_stalled(before, now) is expected
