"""MkDocs hook: the command-line reference's option tables, generated from the Typer app.

A page writes ``<!-- cli: NAME -->`` where the usage line and the table of arguments and
options of ``stlplan NAME`` belong, and ``<!-- cli-commands -->`` for the table of commands.
The tables come from the same click objects that parse the command line, so the reference
cannot miss an option; ``tests/docs/test_references.py`` checks that every command has a
section.
"""

from __future__ import annotations

import enum
import re
import typing
from pathlib import Path
from typing import Any

import typer.main

MARKER = re.compile(r"<!--\s*cli:\s*([a-z-]+)\s*-->")
COMMANDS_MARKER = "<!-- cli-commands -->"


def root() -> Any:
    """The ``stlplan`` command group, built from the Typer app (Typer's own click objects)."""
    from stlcg_cli.cli.app import app

    return typer.main.get_command(app)


def command_names() -> list[str]:
    """Every command of ``stlplan``, in the order of ``stlplan --help``."""
    return list(root().commands)


def command(name: str) -> Any:
    """The parsed-command object of ``stlplan NAME``; KeyError naming the commands if none."""
    found = root().commands.get(name)
    if found is None:
        raise KeyError(f"stlplan has no command '{name}'; commands: {', '.join(command_names())}")
    return found


def is_option(param: Any) -> bool:
    """An option (``--name``), as opposed to a positional argument."""
    return any(o.startswith("-") for o in param.opts)


def option_names(name: str) -> set[str]:
    """Every option spelling of ``stlplan NAME``, ``--help`` included."""
    names = {"--help"}
    for param in command(name).params:
        if is_option(param):
            names.update(param.opts)
            names.update(param.secondary_opts)
    return names


def _cell(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|")


def _annotation(param: Any) -> Any:
    annotation = param.type_descriptor.annotation
    if typing.get_origin(annotation) in (list, tuple):
        annotation = typing.get_args(annotation)[0]
    return annotation


def _value(param: Any) -> str:
    if getattr(param, "is_flag", False):
        return "flag"
    annotation = _annotation(param)
    if isinstance(annotation, type) and issubclass(annotation, enum.Enum):
        return " \\| ".join(f"`{e.value}`" for e in annotation)
    kind = {int: "integer", float: "number", str: "text", Path: "path"}.get(annotation, "text")
    return f"{kind}, repeatable" if param.multiple else kind


def _default(param: Any) -> str:
    if param.required:
        return "required"
    default = param.default
    if default is None or default is False or callable(default):
        return ""
    if isinstance(default, enum.Enum):
        default = default.value
    return f"`{default}`"


def _names(param: Any) -> str:
    if not is_option(param):
        return f"`{_metavar(param)}`"
    names = ", ".join(f"`{o}`" for o in param.opts)
    if param.secondary_opts:
        names += " / " + ", ".join(f"`{o}`" for o in param.secondary_opts)
    return names


def _metavar(param: Any) -> str:
    name = (param.metavar or param.name or "").upper()
    return name if name.endswith("...") or param.nargs != -1 else f"{name}..."


def _usage(name: str) -> str:
    arguments = [_metavar(p) for p in command(name).params if not is_option(p)]
    return " ".join([f"stlplan {name} [OPTIONS]", *arguments])


def render_command(name: str) -> str:
    """The usage line and the table of every argument and option of ``stlplan NAME``."""
    lines = [
        f"`{_usage(name)}`",
        "",
        "| argument or option | value | default | meaning |",
        "| --- | --- | --- | --- |",
    ]
    for param in command(name).params:
        help_text = getattr(param, "help", None) or ""
        lines.append(f"| {_names(param)} | {_value(param)} | {_default(param)} | "
                     f"{_cell(help_text)} |")
    lines.append("| `--help` | flag |  | Show the command's help and exit. |")
    return "\n".join(lines)


def render_commands() -> str:
    """A table of the commands with the first sentence of each one's help."""
    lines = ["| command | what it does |", "| --- | --- |"]
    for name, found in root().commands.items():
        first = (found.help or "").split("\n\n")[0]
        lines.append(f"| [`stlplan {name}`](#stlplan-{name}) | {_cell(first)} |")
    return "\n".join(lines)


def render(markdown: str) -> str:
    """Replace every marker in a page's Markdown."""
    markdown = markdown.replace(COMMANDS_MARKER, render_commands())
    return MARKER.sub(lambda m: render_command(m.group(1)), markdown)


def on_page_markdown(markdown: str, **_: Any) -> str:
    """MkDocs event: expand the markers of every page."""
    return render(markdown)
