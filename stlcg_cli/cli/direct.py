"""A plain `stlplan eval` command line run without Typer's option parsing.

Typer (0.29) coerces every option value through pydantic, whose import costs about 0.1 s of
CPU per process, a quarter of a whole `eval` run on a 100,000-sample trace. A command line
made only of eval's own options, each spelled out and each value well formed, means exactly
one call of the ``eval_`` command function, so it is called directly. Anything else (``--help``,
``--opt=value``, a repeated option, a value Typer might read differently, a missing
``--trace``) returns None and goes through Typer as usual, messages and exit codes included.

The options it knows are read from ``eval_``'s own declaration (its ``typer.Option`` names,
types and defaults), so this is no second definition of the command line: an option added to
``eval_`` is read here too, or sends the command line to Typer.
"""

from __future__ import annotations

import inspect
import re
import types
import typing
from enum import Enum
from functools import cache
from pathlib import Path
from typing import Any

#: A number as both Python and Typer read it the same way (inf and nan included).
_NUMBER = re.compile(r"[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|inf|nan)", re.IGNORECASE)


@cache
def _declared() -> tuple[str, dict[str, tuple[str, type]], dict[str, Any], dict[str, None]]:
    """From ``eval_``'s signature: the positional argument's name, option spelling ->
    (parameter, type), each optional parameter's default, and the required parameters."""
    import typer.models

    from .eval_cmd import eval_

    hints = typing.get_type_hints(eval_, include_extras=True)
    positional = ""
    options: dict[str, tuple[str, type]] = {}
    defaults: dict[str, Any] = {}
    required: dict[str, None] = {}
    for name, param in inspect.signature(eval_).parameters.items():
        base, *meta = typing.get_args(hints[name])
        info = next(m for m in meta if isinstance(m, typer.models.ParameterInfo))
        kind = _plain(base)
        if param.default is inspect.Parameter.empty:
            required[name] = None
        else:
            defaults[name] = param.default
        if isinstance(info, typer.models.ArgumentInfo):
            positional = name
            continue
        # with Annotated, an option's first spelling stands where its default would
        spellings = [info.default, *(info.param_decls or ())]
        for spelling in spellings:
            if isinstance(spelling, str) and spelling.startswith("-"):
                options[spelling] = (name, kind)
    return positional, options, defaults, required


def _plain(hint: Any) -> type:
    """``float`` from ``float | None``; the type itself otherwise."""
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        (inner,) = [a for a in typing.get_args(hint) if a is not type(None)]
        return typing.cast(type, inner)
    return typing.cast(type, hint)


def parse_eval_args(argv: list[str]) -> dict[str, Any] | None:
    """The keyword arguments of ``eval_`` for a plain `eval ...` command line, or None."""
    if not argv or argv[0] != "eval":
        return None
    positional, options, defaults, required = _declared()
    found: dict[str, Any] = {}
    i = 1
    while i < len(argv):
        token = argv[i]
        if token in options:
            name, kind = options[token]
            if kind is bool:
                value: Any = True
                i += 1
            elif i + 1 >= len(argv):
                return None
            else:
                value = _value(argv[i + 1], kind)
                if value is None:
                    return None
                i += 2
        elif token.startswith("-") or positional in found:
            return None
        else:
            name, value, i = positional, token, i + 1
        if name in found:
            return None
        found[name] = value
    # every parameter without a default (the spec, --trace) must be given
    if any(d is None and n not in found for n, d in required.items()):
        return None
    return {**{n: d for n, d in defaults.items() if n not in required}, **found}


def _value(text: str, kind: type) -> Any:
    """The value of an option's text as Typer would read it, or None where unsure."""
    if kind is float:
        return float(text) if _NUMBER.fullmatch(text) else None
    if isinstance(kind, type) and issubclass(kind, Enum):
        return next((member for member in kind if member.value == text), None)
    if kind is Path:
        return Path(text)
    if kind is str:
        return text
    return None


def run_eval(kwargs: dict[str, Any]) -> int:
    """Run the eval command with parsed arguments; the exit code Typer would give."""
    import typer

    from .eval_cmd import eval_

    try:
        eval_(**kwargs)
    except typer.Exit as done:
        return done.exit_code
    return 0
