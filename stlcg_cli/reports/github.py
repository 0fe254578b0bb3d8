"""GitHub Actions workflow commands (``::error file=...,line=...,col=...::message``) from cases.

Escaping follows the runner's rules: in the message ``%``, CR and LF become ``%25``, ``%0D``
and ``%0A``; property values additionally escape ``:`` and ``,`` (``%3A``, ``%2C``). Other
control characters and line separators, which the runner has no escape for, are written as
backslash escapes (``\\x0b``, ``\\u2028``): a command is always exactly one line.
"""

from __future__ import annotations

from collections.abc import Iterable

from ..errors import printable
from .cases import ERROR, FAILED, Case


def escape_data(text: str) -> str:
    """A workflow command's message, escaped."""
    escaped = text.replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")
    return printable(escaped, lines=False, leading=False)


def escape_property(text: str) -> str:
    """A workflow command's property value, escaped."""
    return escape_data(text).replace(":", "%3A").replace(",", "%2C")


def workflow_command(
    level: str,
    message: str,
    *,
    file: str | None = None,
    line: int | None = None,
    column: int | None = None,
    title: str | None = None,
) -> str:
    """One ``::error``, ``::warning`` or ``::notice`` command line."""
    if level not in ("error", "warning", "notice"):
        raise ValueError(f"level must be error, warning or notice, got {level!r}")
    props = []
    if file:
        props.append(f"file={escape_property(file)}")
        if line is not None:
            props.append(f"line={int(line)}")
            if column is not None:
                props.append(f"col={int(column)}")
    if title:
        props.append(f"title={escape_property(title)}")
    head = f"::{level} {','.join(props)}" if props else f"::{level}"
    return f"{head}::{escape_data(message)}"


def case_commands(cases: Iterable[Case]) -> list[str]:
    """An ``::error`` command for every case that failed or could not be checked."""
    out = []
    for case in cases:
        if case.outcome not in (FAILED, ERROR):
            continue
        text = case.message
        if case.details.startswith(case.message):  # the details go on from the message
            text = case.details
        out.append(workflow_command(
            "error",
            text,
            file=case.file,
            line=case.line,
            column=case.column,
            title=f"{case.classname}: {case.name}",
        ))
    return out
