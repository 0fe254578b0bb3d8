"""A plain `stlplan eval` command line run without Typer's option parsing.

Typer (0.29) coerces every option value through pydantic, whose import costs about 0.1 s of
CPU per process, a quarter of a whole `eval` run on a 100,000-sample trace. A command line
made only of eval's own options, each spelled out and each value well formed, means exactly
one call of the ``eval_`` command function, so it is called directly. Anything else (``--help``,
``--opt=value``, a repeated option, a value Typer might read differently, a missing
``--trace``) returns None and goes through Typer as usual, messages and exit codes included.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

#: A number as both Python and Typer read it the same way (inf and nan included).
_NUMBER = re.compile(r"[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|inf|nan)", re.IGNORECASE)

_VALUED = {"--trace": "trace", "--dt": "dt", "--smoothing": "smoothing", "-k": "smoothing",
           "--at": "at", "--resample": "resample"}
_RESAMPLE = ("refuse", "previous", "linear")
_FLAGS = {"--json": "as_json"}


def parse_eval_args(argv: list[str]) -> dict[str, Any] | None:
    """The keyword arguments of ``eval_`` for a plain `eval ...` command line, or None."""
    if not argv or argv[0] != "eval":
        return None
    found: dict[str, str | bool] = {}
    spec = None
    i = 1
    while i < len(argv):
        token = argv[i]
        if token in _FLAGS:
            key, i = _FLAGS[token], i + 1
            value: str | bool = True
        elif token in _VALUED:
            if i + 1 >= len(argv):
                return None
            key, value, i = _VALUED[token], argv[i + 1], i + 2
        elif token.startswith("-") or spec is not None:
            return None
        else:
            spec, i = token, i + 1
            continue
        if key in found:
            return None
        found[key] = value
    if spec is None or "trace" not in found:
        return None
    numbers = {}
    for key in ("dt", "smoothing"):
        text = found.get(key)
        if text is not None:
            if not isinstance(text, str) or not _NUMBER.fullmatch(text):
                return None
            numbers[key] = float(text)
    at = found.get("at", "start")
    resample = found.get("resample", "refuse")
    if at not in ("start", "all") or resample not in _RESAMPLE:
        return None
    from .eval_cmd import At, Resample

    return {
        "spec": spec,
        "trace": Path(str(found["trace"])),
        "dt": numbers.get("dt"),
        "smoothing": numbers.get("smoothing"),
        "at": At(at),
        "as_json": bool(found.get("as_json", False)),
        "resample": Resample(resample),
    }


def run_eval(kwargs: dict[str, Any]) -> int:
    """Run the eval command with parsed arguments; the exit code Typer would give."""
    import typer

    from .eval_cmd import eval_

    try:
        eval_(**kwargs)
    except typer.Exit as done:
        return done.exit_code
    return 0
