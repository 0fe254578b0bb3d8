"""Reading a spec argument: literal text, or @path to a file holding it."""

from __future__ import annotations

from pathlib import Path

from ..io import read_text_file
from ..stl import ast
from ..stl.parser import parse_formula


def read_spec(argument: str) -> tuple[str, str | None]:
    """The spec text and its source file (None for a literal) from a CLI argument."""
    if argument.startswith("@"):
        path = Path(argument[1:])
        return read_text_file(path, "spec file"), str(path)
    return argument, None


def load_spec(argument: str) -> tuple[ast.Formula, str, str | None]:
    """Parse a CLI spec argument; returns the formula, its text and its source."""
    text, source = read_spec(argument)
    return parse_formula(text, source=source), text, source


def warn_traps(formula: ast.Formula, text: str | None, source: str | None) -> None:
    """Print a located warning on stderr for each trap in the formula (``a == b``)."""
    import sys

    from ..stl.traps import formula_warnings

    for warning in formula_warnings(formula, text=text, source=source):
        print(f"warning: {warning}", file=sys.stderr)
