"""The global search for the starting design: the batch against single runs, the gate, and
two small missions where plain local cg fails from the initial design and the search wins."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import jax
import jax.numpy as jnp
import jsonschema
import numpy as np
import pytest

from stlcg_cli.errors import SpecError
from stlcg_cli.judging import plan_document
from stlcg_cli.mission.loader import parse_mission
from stlcg_cli.mission.simulate import initial_theta
from stlcg_cli.planning import plan, settings_for
from stlcg_cli.problem import make_problem, make_theta_optimizer, projected_adam
from stlcg_cli.search import MultiStart, SearchSettings, draw_starts, loss_at
from stlcg_cli.search import _search as search_mod
from tests.helpers import SMALL

SCHEMA = Path(__file__).parents[2] / "stlcg_cli" / "schemas" / "plan.schema.json"
FAST = {"adversary_budget": 64, "adversary_restarts": 4, "adversary_iterations": 30}

# Either-or with a trap: target A, nearer the start, lies inside a moat the point may not
# enter (0.4 wide, more than one step of 0.25 m), so A cannot be reached; B, 2 m the other
# way, can. From u = 0 the smooth max weighs A (0.8 m away) over B (1.8 m), so the local
# optimiser walks into the moat's edge and stays there.
MOAT = """
name: either-or-moat
dynamics: {model: single-integrator}
time: {horizon: 4.0, dt: 0.25}
formulas:
  in_a: "px >= 0.8 and px <= 1.2 and py >= -0.2 and py <= 0.2"
  in_b: "px >= -2.2 and px <= -1.8 and py >= -0.2 and py <= 0.2"
  in_moat: "px >= 0.4 and px <= 1.6 and py >= -0.6 and py <= 0.6 and not in_a"
spec: "G (not in_moat) and (F (G in_a) or F (G in_b))"
design:
  kind: open-loop
  input_bounds: {vx: [-1, 1], vy: [-1, 1]}
exogenous:
  initial_state: {px: [-0.05, 0.05], py: [-0.05, 0.05]}
planner: {initial_examples: 2, max_rounds: 2, smoothing: 50, inner_iterations: 200, starts: 8}
"""

# Keys before doors: reach the goal, and not enter the door region before the key; the key
# lies in a pocket whose walls open away from the start. The local optimiser heads for the
# goal and pushes the path against the pocket's bottom wall, never round it.
KEYS = """
name: key-in-a-pocket
dynamics: {model: single-integrator}
time: {horizon: 8.0, dt: 0.25}
formulas:
  in_goal: "px >= 2.3 and px <= 2.7 and py >= -0.2 and py <= 0.2"
  in_door: "px >= 1.2 and px <= 1.6 and py >= -0.6 and py <= 0.6"
  in_key: "px >= -0.2 and px <= 0.2 and py >= 1.4 and py <= 1.8"
  bottom: "px >= -0.7 and px <= 0.7 and py >= 0.8 and py <= 1.2"
  sides: "(px >= -0.7 and px <= -0.3 or px >= 0.3 and px <= 0.7) and py >= 0.8 and py <= 2.0"
  in_wall: "bottom or sides"
spec: "G (not in_wall) and F (in_goal) and ((not in_door) U in_key)"
design:
  kind: open-loop
  input_bounds: {vx: [-1, 1], vy: [-1, 1]}
exogenous:
  initial_state: {px: [-0.05, 0.05], py: [-0.05, 0.05]}
planner: {initial_examples: 2, max_rounds: 2, smoothing: 50, inner_iterations: 200, starts: 8}
"""

# The small reach mission (tests.helpers.SMALL): the local method works there.


@pytest.fixture(scope="module")
def moat():
    return parse_mission(MOAT, "moat.yaml")


@pytest.fixture(scope="module")
def moat_plans(moat):
    off = plan(moat, settings_for(moat, {"search": "off", **FAST}), 0)
    # the multi-start batch on its own: the MIP seed (tried first by default) is off here
    auto = plan(moat, settings_for(moat, {"mip_seed": "off", **FAST}), 0)
    return off, auto


def exact_worst(problem, theta, chis) -> float:
    """Exact robustness, worst over the chis, one at a time (the reference)."""
    return min(float(problem.rho_exact(theta, jnp.asarray(c))) for c in chis)


def test_local_cg_fails_the_moat_and_the_search_succeeds(moat, moat_plans):
    off, auto = moat_plans
    assert off.status == "not-robust" and off.worst.rho < 0
    assert off.rho_nominal < 0  # stuck at the moat even for the nominal start
    assert auto.status == "robust" and auto.worst.rho > 0
    report = auto.search
    assert report.ran and report.mode == "auto"
    assert report.scores[0].kind == "local" and report.scores[0].rho < 0
    assert report.gate_rho < 0
    assert report.best.kind != "local" and report.best.rho > 0
    assert len(report.scores) == 1 + 8  # the local optimum, then the batch
    assert report.smoothing == [0.5, 5.0, 50.0]
    # the plan ends in B, not anywhere near A
    theta = {k: jnp.asarray(v) for k, v in auto.theta.items()}
    final = np.asarray(problem_rollout_end(moat, theta))
    assert final[0] < -1.7


def problem_rollout_end(mission, theta):
    from stlcg_cli.mission.simulate import rollout_fn

    return rollout_fn(mission)(theta, jnp.zeros(2)).states[-1]


def test_local_cg_fails_keys_before_doors_and_the_search_succeeds():
    mission = parse_mission(KEYS, "keys.yaml")
    off = plan(mission, settings_for(mission, {"search": "off", **FAST}), 0)
    batch = plan(mission, settings_for(mission, {"mip_seed": "off", **FAST}), 0)
    assert off.worst.rho < 0 and off.status == "not-robust"
    assert batch.worst.rho > 0 and batch.status == "robust"
    assert batch.search.ran and batch.search.best.kind != "local"
    # the defaults: the MIP seed (where HiGHS is installed) or the batch, whichever wins
    auto = plan(mission, settings_for(mission, FAST), 0)
    assert auto.worst.rho > 0 and auto.status == "robust"
    assert auto.search.best.kind != "local"


def test_the_plan_file_records_the_search(moat_plans):
    _, auto = moat_plans
    doc = json.loads(json.dumps(plan_document(auto)))
    jsonschema.validate(doc, json.loads(SCHEMA.read_text()))
    s = doc["search"]
    assert s["winner"]["index"] == auto.search.winner
    assert s["winner"]["kind"] == auto.search.best.kind
    assert [x["rho_exact"] for x in s["starts"]] == pytest.approx(
        [x.rho for x in auto.search.scores])
    assert "won with exact robustness" in auto.search.summary()


def test_the_batch_matches_single_runs_and_exact_scores(moat):
    problem = make_problem(moat, 50.0)
    settings = SearchSettings(starts=3, smoothing=50.0, iterations=40)
    theta0 = initial_theta(moat, jnp.float64)
    drawn, kinds = draw_starts(problem.design, theta0, 3, np.random.default_rng(0))
    assert kinds == ["init", "random", "constant"]
    chis = np.asarray([[0.0, 0.0], [0.05, -0.05]])
    mask = jnp.asarray([True, True, False])
    examples = jnp.asarray(np.vstack([chis, [[9.0, 9.0]]]))  # the masked row must not count
    ks = jnp.asarray(settings.schedule())
    batch = MultiStart(problem, settings)
    final, scores = batch({k: jnp.asarray(v) for k, v in drawn.items()}, examples, mask, ks)
    # reference: each start alone, stage after stage, with the unbatched optimiser
    lower, upper = problem.theta_bounds()
    run = jax.jit(projected_adam(loss_at(problem, "mean", 10.0), lower, upper, iterations=40,
                                 learning_rate=0.05))
    for i in range(3):
        theta = {k: jnp.asarray(v[i]) for k, v in drawn.items()}
        for k in settings.schedule():
            theta = run(theta, examples, mask, jnp.asarray(k)).theta
        np.testing.assert_allclose(np.asarray(final["u"][i]), np.asarray(theta["u"]),
                                   rtol=1e-9, atol=1e-10)
        assert scores[i] == pytest.approx(exact_worst(problem, theta, chis), abs=1e-12)
    # other smoothing stages reuse the same compiled program (compiled once, ahead of time)
    compiled = batch._compiled
    again, _ = batch({k: jnp.asarray(v) for k, v in drawn.items()}, examples, mask, ks * 2.0)
    assert batch._compiled is compiled and batch._program._cache_size() == 0
    assert not np.array_equal(np.asarray(again["u"]), np.asarray(final["u"]))


def test_loss_at_the_mission_k_is_the_planner_loss(moat):
    problem = make_problem(moat, 50.0)
    theta = {"u": jnp.asarray(np.random.default_rng(1).uniform(-1, 1, (16, 2)))}
    examples = jnp.asarray([[0.0, 0.0], [0.05, 0.05]])
    mask = jnp.asarray([True, True])
    from stlcg_cli.problem import example_loss

    for objective in ("mean", "soft-worst"):
        want = example_loss(problem, objective, 10.0)(theta, examples, mask)
        got = loss_at(problem, objective, 10.0)(theta, examples, mask, jnp.asarray(50.0))
        assert float(got) == pytest.approx(float(want), rel=1e-12)


def test_draw_starts_stay_in_the_box_and_keep_the_gain():
    mission = parse_mission(SMALL.replace("kind: open-loop", "kind: tracking\n  bounds: [-2, 3]")
                            .replace("  input_bounds: {vx: [-1.5, 1.5], vy: [-1.5, 1.5]}\n", "")
                            .replace("init: {u: [0.0, 0.0]}", "init: {K: [[1, 0], [0, 1]]}"),
                            "t.yaml")
    problem = make_problem(mission, 10.0)
    theta0 = {k: np.asarray(v) for k, v in initial_theta(mission).items()}
    drawn, kinds = draw_starts(problem.design, theta0, 7, np.random.default_rng(3))
    assert kinds == ["init", "random", "constant", "near", "random", "constant", "near"]
    for key, value in drawn.items():
        assert value.shape == (7, *theta0[key].shape)
        assert np.all(value >= -2) and np.all(value <= 3)
        np.testing.assert_array_equal(value[0], theta0[key])
    np.testing.assert_array_equal(drawn["K"], np.broadcast_to(theta0["K"], (7, 2, 2)))
    const = drawn["u_ref"][2]
    assert np.all(const == const[0])  # one row at every knot
    near = drawn["x_ref"][3] - theta0["x_ref"]
    assert np.all(np.abs(near) <= 0.1 * 5 + 1e-12)
    assert len({tuple(drawn["u_ref"][i].ravel()) for i in range(1, 7)}) == 6


def test_the_gate_leaves_a_working_mission_unchanged():
    mission = parse_mission(SMALL, "small.yaml")
    off = plan(mission, settings_for(mission, {"search": "off", **FAST}), 0)
    auto = plan(mission, settings_for(mission, FAST), 0)
    assert not auto.search.ran and "not needed" in auto.search.reason
    assert auto.search.gate_rho > 0  # the gate ran on the nominal chi
    np.testing.assert_array_equal(auto.theta["u"], off.theta["u"])
    assert [h.worst_rho for h in auto.history] == [h.worst_rho for h in off.history]


def test_mip_seed_joins_the_starts(moat, monkeypatch):
    pytest.importorskip("highspy")
    settings = settings_for(moat, {"search": "always", "starts": 1, "continuation": False,
                                   "mip_seed": "on", "mip_seed_time_limit": 20.0, **FAST})
    result = plan(moat, settings, 0)
    report = result.search
    assert report.mip is not None and report.mip.ran, report.mip
    assert [s.kind for s in report.scores] == ["local", "mip"]
    assert report.best.kind == "mip" and report.best.rho > 0
    assert result.status == "robust"
    # without HiGHS the seed is skipped with a note, not an error
    monkeypatch.setattr(importlib.util, "find_spec", lambda name: None)
    result = plan(moat, settings, 0)
    assert not result.search.mip.ran and "HiGHS" in result.search.mip.note
    assert [s.kind for s in result.search.scores] == ["local"]


def test_search_settings_from_mission_and_validation():
    mission = parse_mission(SMALL.replace("objective: soft-worst}", "objective: soft-worst,\n"
                                          "   search: off, starts: 4, continuation: false,\n"
                                          "   mip_seed: true, mip_seed_time_limit: 3}"), "s.yaml")
    s = settings_for(mission)
    assert (s.search, s.starts, s.continuation, s.mip_seed, s.mip_seed_time_limit) == (
        "off", 4, False, "auto", 3.0)
    assert s.search_settings().schedule() == (200.0,)
    assert settings_for(mission, {"search": "always"}).search == "always"
    with pytest.raises(SpecError, match="search"):
        settings_for(mission, {"search": "sometimes"})
    with pytest.raises(SpecError, match="starts"):
        settings_for(mission, {"starts": 0})
    for bad, where in (("continuation: 1", "continuation"), ("starts: 0", "starts"),
                       ("search: maybe", "search"), ("mip_seed: always", "mip_seed")):
        text = SMALL.replace("objective: soft-worst}", f"objective: soft-worst, {bad}}}")
        with pytest.raises(SpecError, match=where):
            parse_mission(text, "bad.yaml")


def one_start_search(moat, mode: str):
    """search_start on the moat with one start, no continuation and no MIP seed: the local
    optimum is the only candidate. (problem, optimizer, theta0, examples, Start)."""
    problem = make_problem(moat, 50.0)
    stepped = make_theta_optimizer(problem, iterations=50, learning_rate=0.05)

    def optimizer(theta, examples, mask):
        return stepped(theta, examples, mask, jnp.asarray(1.0))

    theta0 = initial_theta(moat, jnp.float64)
    examples = jnp.asarray([[0.0, 0.0], [0.03, 0.0]])
    mask = jnp.asarray([True, True])
    settings = SearchSettings(mode=mode, starts=1, continuation=False, mip_seed="off",
                              smoothing=50.0, iterations=50)
    start = search_mod.search_start(problem, settings, theta0, examples, mask, optimizer, 0)
    return problem, optimizer, theta0, examples, start


def test_one_start_without_continuation_scores_the_local_optimum_only(moat):
    problem, optimizer, theta0, examples, start = one_start_search(moat, "always")
    assert [s.kind for s in start.report.scores] == ["local"] and not start.report.ran
    local = optimizer(theta0, examples.at[0].set(jnp.zeros(2)), jnp.asarray([True, False]))
    want = exact_worst(problem, local.theta, np.asarray(examples))
    assert start.report.scores[0].rho == pytest.approx(want, abs=1e-12)


def test_in_auto_a_search_that_beats_no_start_leaves_the_initial_design(moat):
    # the moat's local optimum for the nominal chi violates the spec, so auto searches; with
    # one start and no MIP seed nothing can beat that optimum, and the planner goes on from
    # the initial design (as without a search), not from an optimum fitted to one chi
    _, _, theta0, _, start = one_start_search(moat, "auto")
    assert start.report.gate_rho < 0 and start.report.winner == 0
    assert start.theta is theta0 and start.result is None
    assert "the planner starts from the initial design" in start.report.summary()
