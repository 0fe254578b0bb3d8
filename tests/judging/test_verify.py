"""verify_plan and falsify_plan, the library behind `stlplan verify` and `stlplan falsify`:
their numbers against an independent evaluation (NumPy semantics on simulated tables), their
verdicts, and the one table of exit codes."""

from __future__ import annotations

import numpy as np
import pytest

import stlcg_cli as sp
from stlcg_cli.cli.exits import EXIT_CODES, exit_code
from stlcg_cli.mission.simulate import simulate, table_names
from stlcg_cli.problem import sample_uniform
from tests.helpers import SMALL


@pytest.fixture(scope="module")
def loaded(tmp_path_factory):
    mission = sp.parse_mission(SMALL, "small.yaml")
    settings = sp.settings_for(mission, {"method": "nominal", "inner_iterations": 100})
    result = sp.plan(mission, settings, seed=0)
    path = tmp_path_factory.mktemp("verify") / "small.plan.json"
    sp.write_plan(result, path)
    return sp.load_plan(path)


def numpy_robustness(loaded, chis: np.ndarray) -> np.ndarray:
    """The spec's exact robustness at each chi: a simulated table, then the NumPy semantics."""
    mission = loaded.mission
    tables = simulate(mission, sp.theta_arrays(loaded.theta), chis)["table"]
    names = table_names(mission)
    return np.asarray([
        sp.robustness(mission.spec, {n: table[:, i] for i, n in enumerate(names)}, mission.dt)
        for table in tables
    ])


def test_points_and_samples_match_an_independent_evaluation(loaded):
    space = sp.exogenous_space(loaded.mission)
    given = {"px": 0.15, "py": -0.1}
    report = sp.verify_plan(loaded, given=given, samples=40, seed=3)
    nominal, at_given = report.points
    assert (nominal.label, at_given.label) == ("nominal", "given")
    chis = np.stack([space.nominal, sp.chi_from_values(space, given)])
    np.testing.assert_allclose([nominal.rho_exact, at_given.rho_exact],
                               numpy_robustness(loaded, chis), rtol=1e-9, atol=1e-12)
    sampled = sample_uniform(space, np.random.default_rng(3), 40)
    reference = numpy_robustness(loaded, sampled)
    assert report.samples is not None and report.samples.count == 40
    np.testing.assert_allclose(report.samples.min, reference.min(), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(report.samples.mean, reference.mean(), rtol=1e-9, atol=1e-12)
    assert report.samples.worst_index == int(np.argmin(reference))
    assert report.samples.fraction_satisfied == pytest.approx(np.mean(reference > 0))


def test_the_verdict_is_violated_exactly_when_some_evaluated_chi_fails(loaded):
    for seed in (0, 1):
        report = sp.verify_plan(loaded, samples=25, seed=seed)
        values = [p.rho_exact for p in report.points] + [report.samples.min]
        holds = all(v > 0 for v in values)
        assert report.verdict == (sp.Verdict.SATISFIED if holds else sp.Verdict.VIOLATED)
        assert report.satisfied == holds
        doc = sp.verify_document(report, "small.plan.json")
        assert doc["satisfied"] == holds and doc["points"]["nominal"]["satisfied"] == (
            report.points[0].satisfied)
        assert "certify" not in doc


def test_verify_rejects_bad_arguments_with_spec_errors(loaded):
    with pytest.raises(sp.SpecError, match="--samples"):
        sp.verify_plan(loaded, samples=-1)
    with pytest.raises(sp.SpecError, match="--seed"):
        sp.verify_plan(loaded, seed=-1)
    with pytest.raises(sp.SpecError, match="--max-boxes"):
        sp.verify_plan(loaded, certify=sp.CertifyBudget(max_boxes=0))


def test_falsify_plan_reports_the_worst_chi_it_found(loaded):
    found = sp.falsify_plan(loaded, budget=32, restarts=2, iterations=20, seed=0)
    r = found.result
    np.testing.assert_allclose(r.rho, numpy_robustness(loaded, r.chi[None])[0], rtol=1e-9,
                               atol=1e-12)
    assert found.verdict == (sp.Verdict.SATISFIED if r.robust else sp.Verdict.VIOLATED)
    doc = sp.falsify_document(found, "small.plan.json")
    assert doc["satisfied"] == r.robust and doc["settings"]["budget"] == 32
    assert list(doc["worst_chi"]) == list(sp.exogenous_space(loaded.mission).names)


def test_every_verdict_and_status_has_one_exit_code():
    assert set(EXIT_CODES) == set(sp.Verdict) | set(sp.PlanStatus)
    assert [exit_code(v) for v in sp.Verdict] == [0, 0, 1, 4]
    assert [exit_code(s) for s in sp.PlanStatus] == [0, 1, 1, 3]  # infeasible: 1, as violated
    assert f"{sp.Verdict.CERTIFIED}" == str(sp.Verdict.CERTIFIED) == "certified"
