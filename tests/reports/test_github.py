"""GitHub Actions workflow commands: escaping and the commands for failed cases."""

from __future__ import annotations

import pytest

from stlcg_cli.reports.cases import Case
from stlcg_cli.reports.github import (
    case_commands,
    escape_data,
    escape_property,
    workflow_command,
)


def unescape(text: str) -> str:
    """The runner's decoding, for the round trip."""
    for code, char in (("%0D", "\r"), ("%0A", "\n"), ("%3A", ":"), ("%2C", ","), ("%25", "%")):
        text = text.replace(code, char)
    return text


@pytest.mark.parametrize("text", ["plain", "50% done", "a\nb\r\nc", "%0A literal", "x:y,z",
                                  "100%%\n:,"])
def test_escaping_round_trips_and_leaves_no_raw_separators(text):
    data, prop = escape_data(text), escape_property(text)
    assert "\n" not in data and "\r" not in data
    assert ":" not in prop and "," not in prop and "\n" not in prop
    assert unescape(prop) == text
    assert unescape(data.replace(":", "%3A").replace(",", "%2C")) == text


@pytest.mark.parametrize("brk", ["\x0b", "\x0c", "\x1c", "\x85", "\u2028", "\u2029", "\x00"])
def test_a_command_is_one_line_whatever_the_text(brk):
    line = workflow_command("error", f"a{brk}::error::FORGED", file=f"m{brk}.yaml",
                            title=f"t{brk}")
    assert line.splitlines() == [line]


def test_the_escapes_are_the_runners():
    assert escape_data("50%\r\n") == "50%25%0D%0A"
    assert escape_property("a:b,c%") == "a%3Ab%2Cc%25"


def test_workflow_command_shapes():
    assert workflow_command("error", "boom") == "::error::boom"
    assert workflow_command("warning", "w", file="specs/m.yaml", line=3, column=9) == \
        "::warning file=specs/m.yaml,line=3,col=9::w"
    assert workflow_command("error", "m: x", file="a,b:c.yaml", line=1, title="t: 1") == \
        "::error file=a%2Cb%3Ac.yaml,line=1,title=t%3A 1::m: x"
    # a line without a file, or a column without a line, means nothing to the runner
    assert workflow_command("notice", "n", line=3, column=2) == "::notice::n"
    with pytest.raises(ValueError):
        workflow_command("fatal", "x")


def test_commands_for_failed_and_errored_cases_only():
    cases = [
        Case("reach", "stlplan.verify.m"),
        Case("speed", "stlplan.verify.m", "failed", message="rho -1",
             details="rho -1\nat chi px=1", file="specs/m.yaml", line=9, column=17),
        Case("m.yaml", "stlplan.check", "error", message="bad", file="m.yaml", line=2),
    ]
    assert case_commands(cases) == [
        "::error file=specs/m.yaml,line=9,col=17,title=stlplan.verify.m%3A speed::"
        "rho -1%0Aat chi px=1",
        "::error file=m.yaml,line=2,title=stlplan.check%3A m.yaml::bad",
    ]
