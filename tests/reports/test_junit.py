"""JUnit XML: schema-valid, counts right, locations and details carried, written atomically."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from datetime import datetime, timezone

import pytest
import xmlschema

from stlcg_cli.reports.cases import Case, Suite
from stlcg_cli.reports.junit import clean_text, junit_xml, write_junit
from tests.reports.junitschema import validate

WHEN = datetime(2024, 5, 17, 8, 30, 0, tzinfo=timezone.utc)


def suites() -> list[Suite]:
    return [
        Suite("verify mission-1", (
            Case("reach", "stlplan.verify.mission-1"),
            Case("speed_limit", "stlplan.verify.mission-1", "failed",
                 message="robustness -0.02 at chi px=1, py=2 (t = 14 s, step 7)",
                 details="worst of 1000 chi\nrobustness -0.02", kind="violated",
                 file="specs/m.yaml", line=9, column=17, seconds=0.25),
            Case("spec", "stlplan.verify.mission-1", "failed", message="robustness -0.02",
                 file="specs/m.yaml", line=10, column=7),
        ), properties={"mission": "mission-1", "plan": "p.json"}, seconds=1.5),
        Suite("check bad.yaml", (
            Case("bad.yaml", "stlplan.check", "error", kind="spec-error",
                 message="unknown signal 'rr' (did you mean 'r'?)",
                 details="bad.yaml:3:9: unknown signal 'rr'\n    reach: F rr < 1\n  ^",
                 file="bad.yaml", line=3, column=9),
        )),
    ]


def test_the_document_satisfies_the_junit_schema():
    text = junit_xml(suites(), timestamp=WHEN, hostname="ci-runner")
    validate(text)


def test_the_schema_test_data_can_reject_a_document():
    # a testcase without its required classname and time, and a suite missing properties
    with pytest.raises(xmlschema.XMLSchemaValidationError):
        validate('<testsuites><testsuite name="x" package="p" id="0" '
                 'timestamp="2024-01-01T00:00:00" hostname="h" tests="1" failures="0" '
                 'errors="0" time="0"><testcase name="a"/><system-out/><system-err/>'
                 '</testsuite></testsuites>')
    bad = junit_xml(suites(), timestamp=WHEN).replace("<properties>", "").replace(
        "</properties>", "")
    with pytest.raises(xmlschema.XMLSchemaValidationError):
        validate(bad)


def test_counts_outcomes_and_locations():
    root = ET.fromstring(junit_xml(suites(), timestamp=WHEN, hostname="h"))
    verify, check = root.findall("testsuite")
    assert (verify.get("tests"), verify.get("failures"), verify.get("errors")) == ("3", "2", "0")
    assert (check.get("tests"), check.get("failures"), check.get("errors")) == ("1", "0", "1")
    assert verify.get("timestamp") == "2024-05-17T08:30:00" and verify.get("time") == "1.500000"
    assert [c.get("name") for c in verify.findall("testcase")] == ["reach", "speed_limit", "spec"]
    reach, speed, _spec = verify.findall("testcase")
    assert list(reach) == []
    failure = speed.find("failure")
    assert failure.get("type") == "violated"
    assert failure.get("message") == ("specs/m.yaml:9:17: robustness -0.02 at chi px=1, py=2 "
                                      "(t = 14 s, step 7)")
    assert failure.text == "specs/m.yaml:9:17: worst of 1000 chi\nrobustness -0.02"
    error = check.find("testcase").find("error")
    assert error.get("type") == "spec-error" and error.get("message").startswith("bad.yaml:3:9: ")
    assert error.text.startswith("bad.yaml:3:9: unknown signal")  # not repeated
    props = {p.get("name"): p.get("value") for p in verify.find("properties")}
    assert props == {"mission": "mission-1", "plan": "p.json"}


def test_text_that_xml_cannot_hold_is_replaced_and_markup_is_escaped():
    case = Case("a <b> & \"c\"", "k", "failed", message="x < 1 & y\x00 > 2", details="\x1b[31m")
    text = junit_xml([Suite("s", (case,))], timestamp=WHEN, hostname="h")
    validate(text)
    tc = ET.fromstring(text).find("testsuite/testcase")
    assert tc.get("name") == 'a <b> & "c"'
    assert tc.find("failure").get("message") == "x < 1 & y\ufffd > 2"
    assert clean_text("ok\tline\n") == "ok\tline\n"


def test_an_empty_report_is_valid():
    validate(junit_xml([], timestamp=WHEN, hostname="h"))
    validate(junit_xml([Suite("nothing", ())], timestamp=WHEN, hostname="h"))


def test_bad_outcomes_are_refused():
    with pytest.raises(ValueError, match="outcome"):
        Case("a", "b", "skipped")


def test_write_junit_replaces_the_file_atomically(tmp_path, monkeypatch):
    path = tmp_path / "report.xml"
    path.write_text("old")
    write_junit(path, suites(), timestamp=WHEN, hostname="h")
    validate(path.read_text())
    assert [p.name for p in tmp_path.iterdir()] == ["report.xml"]  # no temporary left

    import os

    def broken(*args):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken)
    with pytest.raises(OSError):
        write_junit(path, suites()[:1], timestamp=WHEN, hostname="h")
    validate(path.read_text())  # still the previous, complete document
    assert [p.name for p in tmp_path.iterdir()] == ["report.xml"]
