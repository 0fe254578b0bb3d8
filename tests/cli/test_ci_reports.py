"""--junit and --github on check, verify, falsify and certify; check on several mission files."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from stlcg_cli.judging import mission_digest
from tests.helpers import CERTIFY_MISSION as MISSION
from tests.helpers import invoke
from tests.reports.junitschema import validate

REPO = Path(__file__).resolve().parents[2]
SPECS = REPO / "specs"


def cases(path: Path) -> dict[str, ET.Element]:
    text = path.read_text(encoding="utf-8")
    validate(text)
    root = ET.fromstring(text)
    return {f"{c.get('classname')}/{c.get('name')}": c for c in root.iter("testcase")}


def suite_cases(path: Path) -> dict[str, dict[str, ET.Element]]:
    """{suite name: {classname/name: testcase}}."""
    root = ET.fromstring(path.read_text(encoding="utf-8"))
    return {s.get("name"): {f"{c.get('classname')}/{c.get('name')}": c
                            for c in s.iter("testcase")} for s in root.iter("testsuite")}


def position(text: str, needle: str) -> tuple[int, int]:
    """1-based line and column of the first occurrence of needle."""
    index = text.index(needle)
    line = text.count("\n", 0, index) + 1
    return line, index - (text.rfind("\n", 0, index) + 1) + 1


# ----------------------------------------------------------------------------- check


def test_check_validates_several_mission_files(tmp_path):
    files = [str(SPECS / "satellite-mission-1.yaml"), str(SPECS / "turtlebot-loiter.yaml")]
    report = tmp_path / "check.xml"
    result = invoke("check", *files, "--junit", str(report))
    assert result.exit_code == 0, result.stderr
    assert f"{files[0]}: mission 'satellite-mission-1' is valid" in result.stdout
    assert "  reach: F r <= 0.1" in result.stdout and "  spec: park and loiter" in result.stdout
    found = cases(report)
    assert set(found) == {"stlplan.check/reach", "stlplan.check/speed_limit",
                          "stlplan.check/spec", "stlplan.check/park", "stlplan.check/loiter"}
    assert all(list(c) == [] for c in found.values())


def test_check_reports_every_bad_file_and_exits_2(tmp_path):
    good = SPECS / "reach-avoid-2d.yaml"
    text = (SPECS / "satellite-mission-1.yaml").read_text()
    bad_text = text.replace('"F (r <= 0.1)"', '"F[0, 3 sec] (r <= 0.1)"')
    bad = tmp_path / "bad.yaml"
    bad.write_text(bad_text)
    broken = tmp_path / "broken.yml"
    broken.write_text("name: [unclosed\n")
    report = tmp_path / "r.xml"
    result = invoke("check", str(bad), str(good), str(broken), "F x > 0", "--junit", str(report),
                    "--github")
    assert result.exit_code == 2
    line, column = position(bad_text, "sec] (r")
    assert f"error: {bad}:{line}:{column}: unknown time unit 'sec' (did you mean 's'?)" \
        in result.stderr
    assert f"error: {broken}:" in result.stderr
    assert "mission 'reach-avoid-2d' is valid" in result.stdout  # the others were still checked
    assert "F x > 0" in result.stdout
    cases(report)  # valid
    found = suite_cases(report)
    assert list(found) == [f"check {bad}", f"check {good}", f"check {broken}", "check spec"]
    (reach,) = found[f"check {bad}"].values()  # the formula where the error is
    assert reach.get("name") == "reach"
    error = reach.find("error")
    assert error.get("type") == "spec-error"
    assert error.get("message").startswith(f"{bad}:{line}:{column}: unknown time unit 'sec'")
    assert all(list(c) == [] for c in found[f"check {good}"].values())
    (broken_case,) = found[f"check {broken}"].values()
    assert broken_case.find("error") is not None and broken_case.get("name") == str(broken)
    assert [list(c) for c in found["check spec"].values()] == [[]]  # the literal spec is fine
    assert (f"::error file={bad},line={line},col={column},title=stlplan.check%3A reach::"
            "unknown time unit 'sec'") in result.stdout


def test_check_of_a_spec_error_in_the_spec_line(tmp_path):
    text = (SPECS / "turtlebot-loiter.yaml").read_text()
    spec_line = next(s for s in text.splitlines() if s.startswith("spec:"))
    bad = tmp_path / "m.yaml"
    bad.write_text(text.replace(spec_line, 'spec: "park and loitr"'))
    report = tmp_path / "r.xml"
    result = invoke("check", str(bad), "--junit", str(report))
    assert result.exit_code == 2 and "(did you mean 'loiter'?)" in result.stderr
    error = cases(report)["stlplan.check/spec"].find("error")
    line, column = position(bad.read_text(), "loitr")
    assert error.get("message").startswith(f"{bad}:{line}:{column}: unknown formula 'loitr'")


def test_check_json_for_several_arguments_is_a_list():
    result = invoke("check", "--json", "F x > 0", str(SPECS / "turtlebot-loiter.yaml"))
    assert result.exit_code == 0
    docs = json.loads(result.stdout)
    assert docs[0]["formula"] == "F x > 0"
    assert docs[1]["kind"] == "mission" and docs[1]["spec"] == "park and loiter"
    assert set(docs[1]["formulas"]) == {"park", "loiter"}


def test_check_warns_about_equality_in_a_mission_at_its_place(tmp_path):
    text = (SPECS / "turtlebot-loiter.yaml").read_text()
    spec_line = next(s for s in text.splitlines() if s.startswith("spec:"))
    path = tmp_path / "eq.yaml"
    path.write_text(text.replace(spec_line, 'spec: "park and loiter and G (r == 0.5)"'))
    result = invoke("check", str(path), "--github")
    assert result.exit_code == 0
    line, column = position(path.read_text(), "r == 0.5")
    assert result.stderr.startswith(f"warning: {path}:{line}:{column}: 'r == 0.5' is an exact")
    assert f"::warning file={path},line={line},col={column}::'r == 0.5'" in result.stdout


def test_pre_commit_manifest_runs_check_on_mission_files():
    import re

    import yaml

    hooks = yaml.safe_load((REPO / ".pre-commit-hooks.yaml").read_text())
    (hook,) = [h for h in hooks if h["id"] == "stlplan-check"]
    assert hook["entry"] == "stlplan check" and hook["language"] == "python"
    pattern = re.compile(hook["files"])
    assert pattern.search("specs/satellite-mission-1.yaml")
    assert pattern.search("specs/sub/m.yml")
    assert not pattern.search("specs/traces/demo.csv") and not pattern.search("README.md")


def test_example_workflow_plans_verifies_certifies_and_uploads():
    import yaml

    flow = yaml.safe_load((REPO / "examples" / "github-workflow.yml").read_text())
    steps = [s for job in flow["jobs"].values() for s in job["steps"]]
    runs = "\n".join(s.get("run", "") for s in steps)
    for command in ("pip install", "stlplan check", "stlplan plan", "stlplan verify",
                    "stlplan certify", "--junit", "--github"):
        assert command in runs, command
    uploads = [s for s in steps if str(s.get("uses", "")).startswith("actions/upload-artifact")]
    paths = "\n".join(str(s["with"]["path"]) for s in uploads)
    env = {k: v for job in flow["jobs"].values() for k, v in job.get("env", {}).items()}
    assert "${{ env.PLAN }}" in paths and env["PLAN"].endswith(".plan.json")
    assert 'stlplan plan "$MISSION" -o "$PLAN"' in runs
    assert "reports/*.xml" in paths


# ----------------------------------------------------------------------------- plans


@pytest.fixture(scope="module")
def plans(tmp_path_factory):
    folder = tmp_path_factory.mktemp("ci")
    mission_file = folder / "go-right.yaml"
    mission_file.write_text(MISSION)
    out = {"mission": mission_file, "folder": folder}
    for name, u in (("good", [[1.0, 0.0]] * 4), ("bad", [[0.0, 0.0]] * 4)):
        path = folder / f"{name}.json"
        path.write_text(json.dumps({
            "schema_version": 1,
            "mission": {"name": "go-right", "source": str(mission_file),
                        "sha256": mission_digest(MISSION), "text": MISSION},
            "theta": {"u": u},
        }))
        out[name] = path
    return out


def test_verify_junit_and_github_point_at_the_failing_formula(plans):
    report = plans["folder"] / "verify.xml"
    result = invoke("verify", str(plans["bad"]), "--samples", "20", "--junit", str(report),
                    "--github")
    assert result.exit_code == 1
    found = cases(report)
    arrive = found["stlplan.verify.go-right/arrive"].find("failure")
    spec = found["stlplan.verify.go-right/spec"].find("failure")
    line, column = position(MISSION, "F (G (d <= 0.5))")
    mission = plans["mission"]
    assert arrive.get("message").startswith(
        f"{mission}:{line}:{column}: formula 'arrive' is violated: robustness -")
    for text in (arrive.get("message"), spec.get("message")):
        assert "at chi px=" in text and "lowest at t = " in text and ", step " in text
    sline, scol = position(MISSION, 'arrive"\ndesign')
    assert spec.get("message").startswith(f"{mission}:{sline}:{scol}: the spec is violated")
    assert (f"::error file={mission},line={line},col={column},"
            "title=stlplan.verify.go-right%3A arrive::formula 'arrive' is violated") \
        in result.stdout


def test_verify_json_carries_verdicts_and_the_worst_case(plans):
    result = invoke("verify", str(plans["bad"]), "--samples", "20", "--json", "--github")
    doc = json.loads(result.stdout)  # the workflow commands went to stderr
    assert "::error file=" in result.stderr
    nominal = doc["points"]["nominal"]
    assert nominal["verdicts"]["exact"] == {"robustness": nominal["rho_exact"],
                                            "satisfied": nominal["satisfied"]}
    assert nominal["verdicts"]["formulas"]["arrive"]["satisfied"] is False
    assert doc["samples"]["verdicts"]["min"]["robustness"] == doc["samples"]["min"]
    worst = doc["worst"]
    assert worst["spec"]["robustness"] == pytest.approx(min(doc["samples"]["min"],
                                                            nominal["rho_exact"]))
    assert worst["spec"]["satisfied"] is False and worst["spec"]["time"] is not None
    assert set(worst["spec"]["chi"]) == {"px", "py"}


def test_a_robust_plan_passes_every_case(plans):
    report = plans["folder"] / "good.xml"
    result = invoke("verify", str(plans["good"]), "--samples", "20", "--junit", str(report),
                    "--github")
    assert result.exit_code == 0 and "::error" not in result.stdout
    found = cases(report)
    assert set(found) == {"stlplan.verify.go-right/arrive", "stlplan.verify.go-right/spec"}
    assert all(list(c) == [] for c in found.values())


def test_certify_junit(plans):
    report = plans["folder"] / "certify.xml"
    result = invoke("certify", str(plans["bad"]), "-q", "--junit", str(report), "--github")
    assert result.exit_code == 1
    spec = cases(report)["stlplan.certify.go-right/spec"].find("failure")
    assert spec.get("type") == "violated" and "at chi px=" in spec.get("message")
    assert "lowest at t = " in spec.get("message")
    report_good = plans["folder"] / "certify-good.xml"
    assert invoke("certify", str(plans["good"]), "-q", "--junit",
                  str(report_good)).exit_code == 0
    assert all(list(c) == [] for c in cases(report_good).values())


def test_falsify_junit(plans):
    report = plans["folder"] / "falsify.xml"
    args = ("--budget", "16", "--restarts", "2", "--iterations", "5", "--junit", str(report))
    assert invoke("falsify", str(plans["bad"]), *args).exit_code == 1
    failure = cases(report)["stlplan.falsify.go-right/arrive"].find("failure")
    assert "at chi px=" in failure.get("message") and "lowest at t = " in failure.get("message")


def test_a_bad_plan_file_gives_an_error_case(plans):
    bad = plans["folder"] / "broken.json"
    bad.write_text("{")
    report = plans["folder"] / "broken.xml"
    result = invoke("verify", str(bad), "--junit", str(report))
    assert result.exit_code == 2
    (case,) = cases(report).values()
    assert case.find("error").get("type") == "spec-error"
    assert "truncated JSON" in case.find("error").get("message")


def test_a_junit_target_that_cannot_be_written_is_refused_first(plans, tmp_path):
    result = invoke("verify", str(plans["good"]), "--junit", str(tmp_path / "no" / "r.xml"))
    assert result.exit_code == 2 and "--junit" in result.stderr and "does not exist" in \
        result.stderr
    mission = plans["mission"]
    before = mission.read_text()
    result = invoke("check", str(mission), "--junit", str(mission))
    assert result.exit_code == 2 and "also an input" in result.stderr
    assert mission.read_text() == before


# ------------------------------------------------------------------ forged workflow commands

FORGED = ["\n::error file=x.yaml,line=1::FORGED", "\r::notice::FORGED",
          "\r\n  ::warning title=FORGED::x", "\u2028::error::FORGED"]


def _recorded_commands(monkeypatch) -> list[str]:
    """Record the workflow commands stlplan means to print."""
    import stlcg_cli.reports.github as github

    made: list[str] = []
    real = github.workflow_command

    def record(*args, **kwargs):
        made.append(real(*args, **kwargs))
        return made[-1]

    monkeypatch.setattr(github, "workflow_command", record)
    return made


def _assert_no_forged_line(result, made):
    for stream in (result.stdout, result.stderr):
        for line in stream.splitlines():
            if line.lstrip().startswith("::"):
                assert line in made, f"forged: {line!r}\n{stream}"


@pytest.mark.parametrize("payload", FORGED)
def test_user_text_cannot_forge_a_workflow_command_in_check(tmp_path, monkeypatch, payload):
    made = _recorded_commands(monkeypatch)
    folder = tmp_path / f"dir{payload}"
    folder.mkdir()
    named = folder / "m.yaml"
    named.write_text(MISSION.replace("name: go-right", f"name: {json.dumps('go' + payload)}"))
    bad = folder / "bad.yaml"  # an unknown key holding the payload, and a line that is one
    bad.write_text(MISSION + f"{json.dumps('k' + payload)}: 1\n" + "x: |\n  ::error::FORGED\n")
    spec = folder / "s.stl"
    spec.write_text("x > 0 and\n::error file=s.stl::FORGED\n")
    for extra in ([], ["--json"]):
        result = invoke("check", str(named), str(bad), "@" + str(spec), "--github", *extra)
        assert result.exit_code == 2
        _assert_no_forged_line(result, made)
    assert made  # the real commands were printed, and only those


def test_user_text_cannot_forge_a_workflow_command_in_verify(plans, monkeypatch):
    made = _recorded_commands(monkeypatch)
    doc = json.loads(plans["bad"].read_text())
    doc["mission"]["source"] = "go" + FORGED[0]
    forged = plans["folder"] / "forged.json"
    forged.write_text(json.dumps(doc))
    result = invoke("verify", str(forged), "--samples", "5", "--github")
    assert result.exit_code == 1
    _assert_no_forged_line(result, made)
    assert any("%0A%3A%3Aerror" in line for line in made)  # the path, escaped, in file=
