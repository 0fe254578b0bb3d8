"""Odd CSVs, chi files and plan files: read correctly or refused with a location (exit 2)."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stlcg_cli.errors import SpecError
from stlcg_cli.traces import load_trace_csv


def test_a_utf8_bom_does_not_hide_the_t_column(tmp_path):
    path = tmp_path / "bom.csv"
    path.write_bytes(b"\xef\xbb\xbft,x\n0,1\n0.5,2\n")
    trace = load_trace_csv(path)
    assert list(trace.signals) == ["t", "x"] and trace.dt == 0.5


def test_lines_are_physical_after_a_multi_line_quoted_header(tmp_path):
    path = tmp_path / "ml.csv"
    path.write_text('t,"x\ny"\n0,1\n0.5,oops\n')
    with pytest.raises(SpecError) as info:
        load_trace_csv(path)
    assert (info.value.line, info.value.column) == (4, 5)


def test_a_single_sample_needs_dt(tmp_path):
    from typer.testing import CliRunner

    from stlcg_cli.cli.app import app

    path = tmp_path / "one.csv"
    path.write_text("t,x\n0,1\n")
    result = CliRunner().invoke(app, ["eval", "x > 0", "--trace", str(path)])
    assert result.exit_code == 2 and "--dt" in result.output
    result = CliRunner().invoke(app, ["eval", "x > 0", "--trace", str(path), "--dt", "0.1"])
    assert result.exit_code == 0


@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity", "1e999"])
def test_a_chi_file_refuses_non_finite_numbers_with_their_place(tmp_path, literal):
    from stlcg_cli.cli._common import read_chi_file

    path = tmp_path / "chi.json"
    path.write_text('[{"px": 0.5},\n  {"px": ' + literal + "}]")
    with pytest.raises(SpecError) as info:
        read_chi_file(path)
    assert (info.value.line, info.value.column) == (2, 10)
    assert literal in info.value.message


# ----------------------------------------------------------------------------- plan files

MISSION = "specs/reach-avoid-2d.yaml"


@pytest.fixture(scope="module")
def plan_doc():
    from pathlib import Path

    from stlcg_cli.judging import SCHEMA_VERSION, mission_digest
    from stlcg_cli.mission.loader import parse_mission
    from stlcg_cli.mission.spaces import design_space

    text = (Path(__file__).resolve().parents[1] / MISSION).read_text()
    space = design_space(parse_mission(text, MISSION))
    return {"schema_version": SCHEMA_VERSION,
            "mission": {"text": text, "sha256": mission_digest(text)},
            "theta": {k: v.tolist() for k, v in space.init.items()}}


def _load(tmp_path, doc):
    from stlcg_cli.judging import load_plan

    path = tmp_path / "plan.json"
    path.write_text(json.dumps(doc))
    return load_plan(path)


def test_a_good_plan_file_loads(tmp_path, plan_doc):
    loaded = _load(tmp_path, plan_doc)
    np.testing.assert_array_equal(loaded.theta["K"], np.asarray(plan_doc["theta"]["K"]))


@pytest.mark.parametrize("cell, fragment", [
    ("1.5", "must be a number"),
    (True, "must be a number"),
    (None, "must be a number"),
    ([1, 2], "must be a number"),
    (1e6, "outside the mission's design box"),
    (-10.5, "outside the mission's design box"),
    (10**400, "too large"),
])
def test_bad_theta_cells_are_refused(tmp_path, plan_doc, cell, fragment):
    doc = copy.deepcopy(plan_doc)
    doc["theta"]["K"][1][2] = cell
    with pytest.raises(SpecError) as info:
        _load(tmp_path, doc)
    assert fragment in info.value.message
    assert "theta['K'][1][2]" in info.value.message


def test_a_ragged_theta_is_refused(tmp_path, plan_doc):
    doc = copy.deepcopy(plan_doc)
    doc["theta"]["K"][1] = [1.0]
    with pytest.raises(SpecError, match="shape"):
        _load(tmp_path, doc)


def test_a_subnormal_dt_is_a_located_error_not_an_overflow():
    from stlcg_cli.stl.analysis import interval_steps
    from stlcg_cli.stl.parser import parse_formula

    formula = parse_formula("F[0, 2] x > 1")
    with pytest.raises(SpecError) as info:
        interval_steps(formula.interval, 1e-320, text="F[0, 2] x > 1")
    assert "too many steps" in info.value.message and info.value.line == 1


@pytest.mark.parametrize("part, value, fragment", [
    ("settings", [], "settings must be a mapping"),
    ("settings", {"smoothing": "abc"}, "settings.smoothing must be a number"),
    ("settings", {"smoothing": 1e9}, "settings.smoothing must be a number in (0, 1e+06]"),
    ("settings", {"smoothing": True}, "settings.smoothing must be a number"),
    ("worst_case", [], "worst_case must be a mapping"),
    ("worst_case", {"chi": {}}, "worst_case.chi lacks"),
    ("worst_case", {"chi": "x"}, "worst_case must be a mapping"),
])
def test_a_plan_file_s_optional_parts_are_checked_and_name_the_file(tmp_path, plan_doc, part,
                                                                    value, fragment):
    doc = copy.deepcopy(plan_doc)
    doc[part] = value
    with pytest.raises(SpecError) as info:
        _load(tmp_path, doc)
    assert fragment in info.value.message
    assert info.value.message.startswith(str(tmp_path / "plan.json") + ": ")


def test_a_plan_file_s_worst_case_is_read_when_present(tmp_path, plan_doc):
    from stlcg_cli.mission.spaces import exogenous_space

    assert _load(tmp_path, plan_doc).worst_chi is None  # optional: written by hand
    loaded = _load(tmp_path, plan_doc)
    names = exogenous_space(loaded.mission).names
    doc = copy.deepcopy(plan_doc)
    doc["worst_case"] = {"chi": {n: 0.01 * i for i, n in enumerate(names)}}
    np.testing.assert_array_equal(_load(tmp_path, doc).worst_chi,
                                  0.01 * np.arange(len(names)))
    doc["worst_case"]["chi"][names[0]] = "x"
    with pytest.raises(SpecError, match=r"worst_case.chi\['.*'\] must be a number"):
        _load(tmp_path, doc)
    doc = copy.deepcopy(plan_doc)
    doc["mission"]["source"] = ["not", "a", "path"]
    with pytest.raises(SpecError, match=r"mission\.source must be"):
        _load(tmp_path, doc)


def test_a_plan_setting_error_is_exit_2_naming_the_plan_file(tmp_path, plan_doc):
    from tests.helpers import invoke

    doc = copy.deepcopy(plan_doc)
    doc["settings"] = {"smoothing": "abc"}
    (tmp_path / "p.json").write_text(json.dumps(doc))
    for command in (["verify", "--samples", "2"], ["certify"], ["falsify"]):
        result = invoke(command[0], str(tmp_path / "p.json"), *command[1:])
        assert result.exit_code == 2, result.stderr
        assert f"error: {tmp_path / 'p.json'}: settings.smoothing" in result.stderr


def test_a_smoothing_just_above_the_limit_is_shown_in_full():
    from stlcg_cli.limits import check_smoothing

    with pytest.raises(SpecError, match=r"got 1000001$"):
        check_smoothing(1000001.0)


@pytest.mark.parametrize("depth", [5_000, 100_000])
@pytest.mark.parametrize("command", ["verify", "simulate"])
def test_json_nested_too_deep_in_a_plan_or_chi_file_is_exit_2(tmp_path, plan_doc, depth,
                                                             command):
    from tests.helpers import invoke

    deep = "[" * depth + "]" * depth
    if command == "verify":
        (tmp_path / "p.json").write_text('{"schema_version": 1, "theta": ' + deep + "}")
        result = invoke("verify", str(tmp_path / "p.json"))
    else:
        (tmp_path / "m.yaml").write_text(plan_doc["mission"]["text"])
        (tmp_path / "chi.json").write_text(deep)
        result = invoke("simulate", str(tmp_path / "m.yaml"), "--chi-file",
                        str(tmp_path / "chi.json"))
    assert result.exit_code == 2, result.stderr
    assert "too deeply" in result.stderr


ROW_VALUES = [0, -1, 2**63, 2**64, 1.5, 1e400, -1e400, float("nan"), "x", "", None, True,
              [0], {"a": 1}, "0"]


@settings(max_examples=80, deadline=None, derandomize=True)
@given(field=st.sampled_from(["mission", "method", "seed", "success", "judge_rho", "wall_s",
                              "compile_s", "examples", "settings", "mip_rho", "certified",
                              "mission_id"]),
       value=st.sampled_from(ROW_VALUES), drop=st.booleans())
def test_any_malformed_bench_row_is_a_located_error_or_a_row(tmp_path_factory, field, value,
                                                             drop):
    from stlcg_cli.bench.results import read_results
    from stlcg_cli.bench.trials import summary_markdown

    folder = tmp_path_factory.mktemp("rows")
    row = {"mission": "m", "method": "cg", "seed": 0, "success": True, "judge_rho": 0.1,
           "wall_s": 1.0, "compile_s": 0.5, "examples": 3}
    if drop:
        row.pop(field, None)
    else:
        row[field] = value
    (folder / "results.jsonl").write_text(json.dumps(row) + "\n")
    try:
        rows, _ = read_results(folder / "results.jsonl")
    except SpecError as err:
        assert err.message.startswith(f"{folder / 'results.jsonl'}:1: not a bench row")
        return
    summary_markdown(rows)  # what a resume and plot go on to do never fails
