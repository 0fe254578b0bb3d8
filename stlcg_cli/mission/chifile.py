"""Chi files: a JSON list of exogenous values, e.g. ``[{"px": 11.0, "vy": -0.5}]`` (the mip
method's ``--chi-file`` and ``simulate --chi-file``)."""

from __future__ import annotations

import math
from pathlib import Path

from ..errors import SpecError
from ..io import parse_json, read_text_file


class _NonFiniteError(Exception):
    def __init__(self, literal: str) -> None:
        self.literal = literal


def _refuse_constant(literal: str) -> float:
    raise _NonFiniteError(literal)


def _finite_float(literal: str) -> float:
    value = float(literal)
    if not math.isfinite(value):  # 1e999
        raise _NonFiniteError(literal)
    return value


def _non_finite_error(path: Path, text: str, literal: str) -> SpecError:
    """A located error for the first NaN, Infinity or overflowing number in a chi file."""
    import re

    from ..limits import clip_quote

    found = re.search(r"(?<![\w.\"])" + re.escape(literal) + r"(?![\w.\"])", text)
    start = found.start() if found else 0
    line = text.count("\n", 0, start) + 1
    column = start - (text.rfind("\n", 0, start) + 1) + 1
    return SpecError(f"{clip_quote(literal)} is not a finite number; chi values must be finite",
                     text=text, line=line, column=column, source=str(path))


def read_chi_file(path: Path) -> list[dict[str, object]]:
    """A JSON list of objects mapping exogenous names to values (finite numbers only:
    NaN, Infinity and overflowing numbers such as 1e999 are located errors)."""
    text = read_text_file(path, "chi file")
    try:
        data = parse_json(text, path, "chi file", parse_constant=_refuse_constant,
                          parse_float=_finite_float)
    except _NonFiniteError as bad:
        raise _non_finite_error(path, text, bad.literal) from None
    if not isinstance(data, list) or not all(isinstance(d, dict) for d in data) or not data:
        raise SpecError(f"{path}: expected a non-empty JSON list of objects such as "
                        '[{"px": 11.0, "vy": -0.5}]')
    from ..limits import CHI_ROWS

    if len(data) > CHI_ROWS:
        raise SpecError(f"{path}: {len(data):,} chi, above the limit of {CHI_ROWS:,}")
    return data
