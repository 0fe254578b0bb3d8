"""The planners and the falsifier on a small mission where the answers are known."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest

from stlcg_cli.mission.loader import parse_mission
from stlcg_cli.planning import plan, settings_for
from stlcg_cli.problem import Falsifier, FalsifySettings, corners, latin_hypercube, make_problem
from tests.helpers import SMALL

# A kinematic point must end (and stay) within 0.3 of (1, 0) from any start in a box of
# half-width 0.2; an open-loop plan cannot correct the start, so the best margin is about
# 0.3 - 0.2 * sqrt(2) = 0.017. The nominal start sits at the box's edge (px = -0.2), so a plan
# tuned to it ends 0.4 m off for px = +0.2 and is not robust. The margin is so thin that the
# mean-over-examples objective oscillates between counterexamples here; the soft worst case
# objective converges in three rounds.

FAST_ADVERSARY = {"adversary_budget": 64, "adversary_restarts": 4, "adversary_iterations": 30}


@pytest.fixture(scope="module")
def mission():
    return parse_mission(SMALL, "small.yaml")


@pytest.fixture(scope="module")
def cg_result(mission):
    return plan(mission, settings_for(mission, {"learning_rate": 0.05, **FAST_ADVERSARY}), 0)


def test_cg_converges_to_a_robust_plan(mission, cg_result):
    assert cg_result.status == "robust"
    assert cg_result.worst.rho > 0
    assert len(cg_result.history) <= 6
    assert cg_result.history[-1].worst_rho == cg_result.worst.rho
    # counterexamples were added for every round that ended violated
    assert int(cg_result.counterexample.sum()) == len(cg_result.history) - 1


def test_cg_plan_survives_an_independent_falsifier(mission, cg_result):
    problem = make_problem(mission, 200.0)
    judge = Falsifier(problem, FalsifySettings(budget=256, restarts=8, iterations=50))
    theta = {k: jnp.asarray(v) for k, v in cg_result.theta.items()}
    verdict = judge(theta, np.random.default_rng(123))
    assert verdict.rho > 0
    assert verdict.rho <= 0.3 - 0.2 * np.sqrt(2) + 1e-9  # cannot beat the geometric optimum


def test_nominal_plan_is_not_robust(mission):
    result = plan(mission, settings_for(mission, {"method": "nominal", **FAST_ADVERSARY}), 0)
    assert result.status == "not-robust"
    assert result.rho_nominal > 0.1  # the nominal start is served well
    assert result.worst.rho < 0  # a corner is not
    assert len(result.examples) == 1


def test_dr_uses_its_examples_in_one_round(mission):
    result = plan(mission, settings_for(mission, {"method": "dr", "dr_examples": 6,
                                                  **FAST_ADVERSARY}), 1)
    assert len(result.history) == 1
    assert result.examples.shape == (6, 2)


def test_falsifier_finds_a_planted_counterexample(mission):
    # u = (1.05, 0.05) / 2 s carries p0 to p0 + (1.05, 0.05): only starts near the (0.2, 0.2)
    # corner end farther than 0.3 from the goal; everything else satisfies the spec.
    problem = make_problem(mission, 200.0)
    theta = {"u": jnp.tile(jnp.asarray([1.05, 0.05]) / 2.0, (8, 1))}
    nominal = float(problem.rho_exact(theta, jnp.asarray([0.0, 0.0])))
    assert nominal > 0.2
    for corner in ([-0.2, -0.2], [-0.2, 0.2], [0.2, -0.2]):
        assert float(problem.rho_exact(theta, jnp.asarray(corner))) > 0
    worst_possible = 0.3 - np.hypot(0.25, 0.25)
    found = Falsifier(problem, FalsifySettings(budget=32, restarts=4, iterations=30))(
        theta, np.random.default_rng(0))
    assert found.rho == pytest.approx(worst_possible, abs=1e-9)  # the corner itself
    np.testing.assert_allclose(found.chi, [0.2, 0.2])
    # Without corners, a space-filling sample plus local search still climbs to it.
    no_corners = FalsifySettings(budget=64, corner_limit=0, restarts=8, iterations=60)
    found = Falsifier(problem, no_corners)(theta, np.random.default_rng(1))
    assert found.rho < 0
    np.testing.assert_allclose(found.chi, [0.2, 0.2], atol=0.02)
    assert found.rho == pytest.approx(worst_possible, abs=0.01)


def test_local_search_improves_on_its_start(mission):
    problem = make_problem(mission, 200.0)
    theta = {"u": jnp.tile(jnp.asarray([1.05, 0.05]) / 2.0, (8, 1))}
    falsifier = Falsifier(problem, FalsifySettings(budget=1, corner_limit=0, restarts=1,
                                                   iterations=80))
    # The only sample is the nominal (-0.2, 0), which ends at distance |(-0.15, 0.05)|; the
    # distance grows fastest towards -y... no: away from (-0.05, -0.05), i.e. to py = +0.2.
    found = falsifier(theta, np.random.default_rng(0))
    start = float(problem.rho_exact(theta, jnp.asarray([-0.2, 0.0])))
    assert found.rho < start - 0.05
    np.testing.assert_allclose(found.chi, [-0.2, 0.2], atol=0.01)
    assert found.rho == pytest.approx(0.3 - np.hypot(0.15, 0.25), abs=0.005)


def test_corner_and_space_filling_samples(mission):
    space = make_problem(mission, 10.0).chi
    rng = np.random.default_rng(0)
    c = corners(space, rng, 16)
    assert {tuple(r) for r in c} == {(-0.2, -0.2), (-0.2, 0.2), (0.2, -0.2), (0.2, 0.2)}
    lhs = latin_hypercube(space, rng, 10)
    assert lhs.shape == (10, 2)
    assert np.all(lhs >= space.lower) and np.all(lhs <= space.upper)
    for j in range(2):  # one sample per stratum in every dimension
        strata = np.floor((lhs[:, j] - space.lower[j]) / (space.upper[j] - space.lower[j]) * 10)
        assert sorted(strata.astype(int)) == list(range(10))


def test_settings_precedence_and_validation(mission):
    s = settings_for(mission)
    assert (s.initial_examples, s.max_rounds, s.smoothing) == (4, 6, 200)
    assert settings_for(mission, {"max_rounds": 2}).max_rounds == 2
    from stlcg_cli.errors import SpecError

    with pytest.raises(SpecError, match="method"):
        settings_for(mission, {"method": "bogus"})
    with pytest.raises(SpecError, match="at least 1"):
        settings_for(mission, {"inner_iterations": 0})


def _stepped_fake(losses_by_scale: dict[float, tuple[float, float]], calls: list[float]):
    """A stand-in compiled optimiser: at each step scale, (start loss, best loss)."""
    from stlcg_cli.problem import ThetaResult

    def stepped(theta, examples, mask, step):
        scale = round(float(step), 6)
        calls.append(scale)
        start, best = losses_by_scale[scale]
        return ThetaResult({"u": theta["u"] + scale}, jnp.asarray(best), jnp.asarray([start, best]))

    return stepped


@pytest.fixture
def one_core(monkeypatch):
    from stlcg_cli.planning import _ahead as ahead_mod

    monkeypatch.setattr(ahead_mod, "spare_core", lambda: False)


def test_a_round_that_ends_where_it_began_retries_at_smaller_steps(one_core):
    from stlcg_cli.planning import RETRY_STEPS, optimise_round

    calls: list[float] = []
    # the full step never beats the start (0.09), a fifth of it does
    stepped = _stepped_fake({1.0: (0.09, 0.09), 0.2: (0.09, 0.07), 0.04: (0.09, 0.08)}, calls)
    result = optimise_round(stepped, {"u": jnp.zeros(2)}, jnp.zeros((1, 1)), jnp.ones(1, bool))
    assert calls == [1.0, RETRY_STEPS[0]]  # stopped once a retry improved
    assert float(result.loss) == 0.07
    np.testing.assert_allclose(result.theta["u"], 0.2)


def test_a_round_that_improved_is_not_retried_and_retries_keep_the_lowest_loss(one_core):
    from stlcg_cli.planning import optimise_round

    calls: list[float] = []
    stepped = _stepped_fake({1.0: (0.09, 0.05)}, calls)
    optimise_round(stepped, {"u": jnp.zeros(2)}, jnp.zeros((1, 1)), jnp.ones(1, bool))
    assert calls == [1.0]
    calls.clear()
    # no step improves: every retry runs, and the lowest loss (the start's) is kept
    stepped = _stepped_fake({1.0: (0.09, 0.09), 0.2: (0.09, 0.0899999), 0.04: (0.09, 0.095)},
                            calls)
    result = optimise_round(stepped, {"u": jnp.zeros(2)}, jnp.zeros((1, 1)), jnp.ones(1, bool))
    assert calls == [1.0, 0.2, 0.04]
    assert float(result.loss) == pytest.approx(0.0899999)


def test_work_ahead_on_the_spare_core_changes_nothing(mission, monkeypatch):
    from stlcg_cli.planning import _ahead as planner_mod

    settings = settings_for(mission, {"learning_rate": 0.05, **FAST_ADVERSARY})
    results = []
    for spare in (False, True):
        monkeypatch.setattr(planner_mod, "spare_core", lambda spare=spare: spare)
        results.append(plan(mission, settings, 1))
    serial, ahead = results
    for key in serial.theta:
        np.testing.assert_array_equal(serial.theta[key], ahead.theta[key])
    assert [h.worst_rho for h in serial.history] == [h.worst_rho for h in ahead.history]


def test_the_retry_run_ahead_is_chosen_as_the_serial_one_would_be(monkeypatch):
    from stlcg_cli.planning import _ahead as planner_mod

    monkeypatch.setattr(planner_mod, "spare_core", lambda: True)
    for table, best in [({1.0: (0.09, 0.09), 0.2: (0.09, 0.07), 0.04: (0.09, 0.08)}, 0.07),
                        ({1.0: (0.09, 0.05), 0.2: (0.09, 0.01), 0.04: (0.09, 0.0)}, 0.05)]:
        calls: list[float] = []
        result = planner_mod.optimise_round(_stepped_fake(table, calls), {"u": jnp.zeros(2)},
                                            jnp.zeros((1, 1)), jnp.ones(1, bool))
        assert float(result.loss) == best
        assert sorted(calls) == [0.2, 1.0]  # the first retry ran ahead; the second never ran


def test_a_round_run_ahead_without_speculation_retries_only_when_needed(monkeypatch):
    from stlcg_cli.planning import _ahead as planner_mod

    monkeypatch.setattr(planner_mod, "spare_core", lambda: True)
    for table, expected in [({1.0: (0.09, 0.05), 0.2: (0.09, 0.01)}, [1.0]),
                            ({1.0: (0.09, 0.09), 0.2: (0.09, 0.07), 0.04: (0.09, 0.08)},
                             [1.0, 0.2])]:  # 0.2 improved, so 0.04 never ran
        calls: list[float] = []
        planner_mod.optimise_round(_stepped_fake(table, calls), {"u": jnp.zeros(2)},
                                   jnp.zeros((1, 1)), jnp.ones(1, bool), speculate=False)
        assert calls == expected


def test_more_counterexamples_per_round_are_distinct_and_violating():
    import numpy as np

    from stlcg_cli.problem import FalsifyResult

    result = FalsifyResult(
        chi=np.array([0.0, 0.0]), rho=-1.0, rho_smooth=-1.0, formulas=np.zeros(1),
        rho_nominal=0.1, effort_nominal=0.0, evaluated=1, seconds=0.0,
        runner_chis=np.array([[0.0, 0.05], [1.0, 0.0], [1.0, 0.01], [2.0, 2.0], [3.0, 0.0]]),
        runner_rhos=np.array([-1.0, -0.5, -0.4, 0.2, -0.1]))
    picked = result.violating_chis(3, tolerance=0.1)
    assert [list(c) for c in picked] == [[0.0, 0.0], [1.0, 0.0], [3.0, 0.0]]
    assert len(result.violating_chis(1, 0.1)) == 1
    holds = FalsifyResult(chi=np.zeros(2), rho=0.5, rho_smooth=0.5, formulas=np.zeros(1),
                          rho_nominal=0.5, effort_nominal=0.0, evaluated=1, seconds=0.0,
                          runner_chis=np.zeros((1, 2)), runner_rhos=np.array([-1.0]))
    assert holds.violating_chis(3, 0.1) == []


def test_counterexamples_per_round_is_a_checked_setting(mission):
    from stlcg_cli.errors import SpecError

    assert settings_for(mission, {"counterexamples": 3}).counterexamples == 3
    with pytest.raises(SpecError, match="planner setting counterexamples must be at least 1"):
        settings_for(mission, {"counterexamples": 0})


def test_the_typed_choices_are_the_vocabularys():
    from stlcg_cli.planning import METHODS, Method, Objective, SearchMode
    from stlcg_cli.problem import OBJECTIVES
    from stlcg_cli.search import SEARCH_MODES

    assert tuple(m.value for m in Method) == METHODS
    assert tuple(m.value for m in SearchMode) == SEARCH_MODES
    assert tuple(m.value for m in Objective) == OBJECTIVES
