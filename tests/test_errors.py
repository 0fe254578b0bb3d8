"""SpecError rendering (file:line:col, source line, caret) and did_you_mean."""

from __future__ import annotations

import pytest

from stlcg_cli import SpecError
from stlcg_cli.errors import did_you_mean


def test_is_a_value_error_with_fields():
    err = SpecError("bad", text="x > 0", line=1, column=3, source="a.stl")
    assert isinstance(err, ValueError)
    assert (err.message, err.text, err.line, err.column, err.source) == (
        "bad",
        "x > 0",
        1,
        3,
        "a.stl",
    )


def test_full_rendering():
    text = "x > 0 and\n  F[3, 1] y > 0\n"
    err = SpecError("empty interval", text=text, line=2, column=4, source="spec.stl")
    assert str(err) == ("spec.stl:2:4: empty interval\n      F[3, 1] y > 0\n       ^")


def test_caret_sits_under_the_column():
    text = "first\nsecond line here"
    for column in range(1, 18):
        lines = str(SpecError("m", text=text, line=2, column=column)).splitlines()
        assert lines[0] == f"2:{column}: m"
        assert lines[1] == "    second line here"
        assert lines[2] == "    " + " " * (column - 1) + "^"
        assert lines[2].index("^") - 4 == column - 1


def test_without_source():
    assert str(SpecError("oops", text="abc", line=1, column=2)) == "1:2: oops\n    abc\n     ^"


def test_message_only():
    err = SpecError("no such spec file: a.stl")
    assert str(err) == "no such spec file: a.stl"
    assert err.line is None and err.column is None


def test_source_without_position():
    assert str(SpecError("empty", source="t.csv")) == "t.csv: empty"


def test_line_without_column_puts_caret_at_start():
    err = SpecError("bad row", text="a\nb,c", line=2, source="t.csv")
    assert str(err) == "t.csv:2: bad row\n    b,c\n    ^"


def test_line_out_of_range_gives_head_only():
    assert str(SpecError("m", text="one line", line=5, column=1)) == "5:1: m"
    assert str(SpecError("m", text="one line", line=0, column=1)) == "0:1: m"


def test_position_without_text_gives_head_only():
    assert str(SpecError("m", line=3, column=7, source="f")) == "f:3:7: m"


def test_empty_text_renders_an_empty_line():
    assert str(SpecError("empty specification", text="", line=1, column=1)) == (
        "1:1: empty specification\n    \n    ^"
    )


def test_tabs_are_one_column_wide():
    # lark counts a tab as one column; the echoed line shows it as one space so that the
    # caret lines up
    err = SpecError("here", text="\tx @ 1", line=1, column=4)
    lines = str(err).splitlines()
    assert lines[1] == "     x @ 1"
    assert lines[2] == "       ^"
    assert lines[1][lines[2].index("^")] == "@"


def test_caret_past_end_of_line():
    lines = str(SpecError("unexpected end", text="x >", line=1, column=4)).splitlines()
    assert lines[2] == "       ^"


def test_with_source_keeps_everything_else():
    err = SpecError("m", text="x > ", line=1, column=5)
    named = err.with_source("mission.yaml")
    assert isinstance(named, SpecError)
    assert (named.message, named.text, named.line, named.column) == ("m", "x > ", 1, 5)
    assert str(named).startswith("mission.yaml:1:5: m\n")
    assert err.source is None  # the original is unchanged


def test_shifted_on_first_line_adds_the_column():
    inner = SpecError("bad", text="x @ 1", line=1, column=3)
    doc = "goal:\n  spec: x @ 1\n"
    moved = inner.shifted(doc, line=2, column=9, source="m.yaml")
    assert (moved.line, moved.column, moved.source) == (2, 11, "m.yaml")
    lines = str(moved).splitlines()
    assert lines[0] == "m.yaml:2:11: bad"
    assert lines[1] == "      spec: x @ 1"
    assert lines[1][lines[2].index("^")] == "@"


def test_shifted_on_later_line_keeps_the_column():
    inner = SpecError("bad", text="x > 0 and\n  y @ 1", line=2, column=5)
    moved = inner.shifted("a\nb\nc\nd\n", line=3, column=9)
    assert (moved.line, moved.column) == (4, 5)


def test_shifted_without_position_uses_the_start():
    moved = SpecError("bad").shifted("a\nb", line=2, column=3, source="m")
    assert (moved.line, moved.column, moved.source) == (2, 3, "m")


def test_can_be_raised_and_caught_as_value_error():
    with pytest.raises(ValueError, match="1:1: boom"):
        raise SpecError("boom", text="x", line=1, column=1)


def test_args_hold_the_rendered_text():
    err = SpecError("boom", text="x", line=1, column=1)
    assert err.args == (str(err),)


# ----------------------------------------------------------------------------- did_you_mean


@pytest.mark.parametrize(
    ("name", "candidates", "expected"),
    [
        ("nrom", ["abs", "norm", "min"], " (did you mean 'norm'?)"),
        ("spead", {"speed", "x", "y"}, " (did you mean 'speed'?)"),
        ("px", ("px_", "py"), " (did you mean 'px_'?)"),
        ("xx", ["x", "t"], " (did you mean 'x'?)"),
        ("altitude", ["x", "y"], ""),
        ("foo", [], ""),
        ("anything", set(), ""),
    ],
)
def test_did_you_mean(name, candidates, expected):
    assert did_you_mean(name, candidates) == expected


def test_did_you_mean_is_deterministic():
    # two equally close candidates: the answer does not depend on set iteration order
    answers = {did_you_mean("ab", set(c)) for c in (["aa", "bb"], ["bb", "aa"])}
    assert len(answers) == 1


# ------------------------------------------------------------------- printable user text

BREAKS = ["\n", "\r", "\r\n", "\x0b", "\x0c", "\x1c", "\x85", "\u2028", "\u2029"]


def _command_lines(text: str) -> list[str]:
    """Lines a CI runner might read as workflow commands (any line break, blanks trimmed)."""
    return [line for line in text.splitlines() if line.lstrip().startswith("::")]


@pytest.mark.parametrize("brk", BREAKS)
def test_user_text_cannot_start_a_line_of_an_error(brk):
    from stlcg_cli.errors import printable

    forged = f"a{brk}::error file=x.yaml::FORGED"
    err = SpecError(f"unknown key '{forged}'", source=f"m{brk}::warning::x.yaml",
                    text=f"key: 1\n  ::error file=x::FORGED {brk}y\n", line=2, column=3)
    assert _command_lines(str(err)) == []
    assert _command_lines(printable(forged)) == []
    assert _command_lines(printable(f"  ::notice::x\n{forged}")) == []
    assert "\\" in printable(forged, lines=False)


def test_printable_escapes_controls_and_surrogates_and_keeps_ordinary_text():
    from stlcg_cli.errors import printable

    assert printable("plain: a/b.yaml, é, 50%") == "plain: a/b.yaml, é, 50%"
    assert printable("a\x1b[31mb\x00c\ud800") == "a\\x1b[31mb\\x00c\\ud800"
    assert printable("two\nlines") == "two\nlines"
    assert printable("two\nlines", lines=False) == "two\\nlines"
    assert printable("::x") == "\\::x" and printable("::x", leading=False) == "::x"


def test_the_caret_stays_under_its_character_when_the_line_is_escaped():
    err = SpecError("here", text="a\x1bb @", line=1, column=5)
    lines = str(err).splitlines()
    assert lines[1] == "    a\\x1bb @" and lines[1][lines[2].index("^")] == "@"
    err = SpecError("here", text="  ::error x", line=1, column=5)
    lines = str(err).splitlines()
    assert lines[1] == "      \\::error x" and lines[1][lines[2].index("^")] == "e"
