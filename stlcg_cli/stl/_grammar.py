"""The STL grammar as a Lark parser, and syntax errors worded for people.

The grammar is package data (``grammars/stl.lark`` in a source checkout), analysed once per
process and cached between processes. A Lark syntax error becomes a :class:`SpecError` at
the offending line and column, naming what was expected in the language's own words.
"""

from __future__ import annotations

import hashlib
import os
import re
from functools import lru_cache
from pathlib import Path

from lark import Lark, Token, Tree
from lark import __version__ as lark_version
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from ..errors import SpecError
from ..grammar_file import grammar_text as grammar_text
from ._units import TIME_UNITS

_TOKEN_NAMES = {
    "LPAR": "'('",
    "RPAR": "')'",
    "LSQB": "'['",
    "RSQB": "']'",
    "COMMA": "','",
    "NUMBER": "a number",
    "NAME": "a name",
    "REL": "a comparison (< <= > >= ==)",
    "PLUS": "'+'",
    "MINUS": "'-'",
    "STAR": "'*'",
    "SLASH": "'/'",
    "CIRCUMFLEX": "'^'",
    "COLON": "':'",
    "$END": "end of input",
}


def _grammar_cache(grammar: str) -> str | bool:
    """Where Lark keeps the analysed grammar between processes (False: do not cache).

    A file in the user's own cache folder ($XDG_CACHE_HOME or ~/.cache, then stlplan/),
    never a shared temporary folder; Lark checks a SHA-256 of the grammar and options stored
    in it and rebuilds on any mismatch or read error. STLPLAN_NO_CACHE=1 turns it off.
    """
    if os.environ.get("STLPLAN_NO_CACHE", "") not in ("", "0"):
        return False
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    folder = Path(base) / "stlplan" / "grammar"
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    digest = hashlib.sha256(grammar.encode("utf-8")).hexdigest()[:16]
    return str(folder / f"stl-{digest}-lark-{lark_version}.pickle")


@lru_cache(maxsize=1)
def _parser() -> Lark:
    grammar = grammar_text()
    return Lark(
        grammar,
        parser="lalr",
        lexer="basic",  # keywords are reserved everywhere, not only where they may appear
        propagate_positions=True,
        maybe_placeholders=True,
        cache=_grammar_cache(grammar),
    )


def parse_tree(text: str, source: str | None) -> Tree[Token]:
    """The parse tree of STL text; SpecError (line, column, caret) for empty or bad text."""
    if not text.strip() or all(
        not line.strip() or line.strip().startswith("#") for line in text.splitlines()
    ):
        raise SpecError("empty specification", text=text, line=1, column=1, source=source)
    try:
        return _parser().parse(text)
    except UnexpectedInput as err:
        raise _syntax_error(err, text, source) from None


def _syntax_error(err: UnexpectedInput, text: str, source: str | None) -> SpecError:
    line = getattr(err, "line", None)
    column = getattr(err, "column", None)
    if isinstance(err, UnexpectedEOF) or line in (None, -1):
        lines = text.splitlines() or [""]
        line, column = len(lines), len(lines[-1]) + 1
        message = "unexpected end of input"
    elif isinstance(err, UnexpectedCharacters):
        message = f"unexpected character {err.char!r}"
    elif isinstance(err, UnexpectedToken):
        token = err.token
        shown = "end of input" if token.type == "$END" else repr(str(token))
        message = f"unexpected {shown}"
        if token.type == "$END":
            lines = text.splitlines() or [""]
            line, column = len(lines), len(lines[-1]) + 1
    else:  # Lark raises no other kind of UnexpectedInput
        message = "syntax error"
    hint = _relation_hint(err, text)
    if hint:
        return SpecError(hint, text=text, line=line, column=column, source=source)
    stray = _stray_unit(err, text)
    if stray is not None:
        name, start = stray
        line = text.count("\n", 0, start) + 1
        column = start - (text.rfind("\n", 0, start) + 1) + 1
        return SpecError(f"unexpected {name!r}; expected ',', ']' or a time unit (ms, s, min, h)",
                         text=text, line=line, column=column, source=source)
    expected = sorted(
        {_TOKEN_NAMES.get(e, _keyword_name(e)) for e in (getattr(err, "expected", None) or [])}
    )
    if expected:
        if len(expected) > 8:
            expected = [*expected[:8], "..."]
        message += "; expected " + ", ".join(expected)
    return SpecError(message, text=text, line=line, column=column, source=source)


_NUMBER_THEN_NAME = re.compile(r"[0-9.]\s*([A-Za-z_][A-Za-z0-9_]*)\s*$")


def _stray_unit(err: UnexpectedInput, text: str) -> tuple[str, int] | None:
    """(name, offset) of a name after an interval bound that was not a unit (``F[1, 2 x > 0``).

    The grammar reads ``NUMBER NAME`` as a bound with a unit, so a missing ']' surfaces one
    token late; the error belongs at the name.
    """
    token = getattr(err, "token", None)
    expected = set(getattr(err, "expected", None) or ())
    if token is None or not expected or not expected <= {"COMMA", "RSQB"}:
        return None
    match = _NUMBER_THEN_NAME.search(text, 0, token.start_pos or 0)
    if match is None or match.group(1) in TIME_UNITS:
        return None
    return match.group(1), match.start(1)


def _relation_hint(err: UnexpectedInput, text: str) -> str | None:
    """A specific message for '!=' and a lone '=', which are not relations of the language."""
    pos = getattr(err, "pos_in_stream", None)
    if pos is None:
        token = getattr(err, "token", None)
        pos = getattr(token, "start_pos", None)
    if pos is None or not 0 <= pos < len(text):
        return None
    if text.startswith("!=", pos):
        return ("'!=' is not a relation of the language: a != b fails only where a equals b "
                "exactly, so its robustness |a - b| gives no margin worth planning for; write "
                "'abs(a - b) >= eps' with the margin eps you need")
    if text[pos] == "=" and isinstance(err, UnexpectedCharacters):
        return ("unexpected '='; relations are <, <=, >, >= and == (equality, rarely robust: "
                "prefer 'abs(a - b) <= eps')")
    return None


def _keyword_name(terminal: str) -> str:
    """A readable name for an anonymous keyword terminal such as ``AND`` or ``__ANON_3``."""
    for literal, term in _literals().items():
        if term == terminal:
            return repr(literal)
    return terminal.lower()


@lru_cache(maxsize=1)
def _literals() -> dict[str, str]:
    out: dict[str, str] = {}
    for term in _parser().terminals:
        pattern = term.pattern
        if pattern.type == "str":
            out[pattern.value] = term.name
    return out
