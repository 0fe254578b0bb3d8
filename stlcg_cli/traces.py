"""Read signal traces from CSV files, with located errors for every kind of bad input."""

from __future__ import annotations

import csv
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import SpecError
from .io import read_text_file
from .limits import clip_quote


@dataclass(frozen=True)
class Trace:
    """Named signals sampled every ``dt`` seconds (``dt`` is None when the file has no t)."""

    signals: dict[str, np.ndarray]
    dt: float | None
    source: str

    @property
    def n_samples(self) -> int:
        return len(next(iter(self.signals.values()))) if self.signals else 0


def load_trace_csv(path: str | Path, *, uniform: bool = True) -> Trace:
    """Load a CSV trace: a header row, then one row per sample; a ``t`` column gives dt.

    Raises SpecError (with file, line and column) for a missing file, a ragged row, a value
    that is not a finite number, a non-increasing ``t`` or an empty trace, and, unless
    ``uniform=False``, a non-uniform ``t`` (then dt is None and :mod:`.resampling` applies).
    """
    path = Path(path)
    source = str(path)
    text = read_text_file(path, "trace file")
    if text.startswith("\ufeff"):  # a UTF-8 byte-order mark (Excel writes one) is no column
        text = text[1:]
    quick = _load_plain_csv(text, source, uniform)
    return quick if quick is not None else _load_checked_csv(text, source, uniform)


class _NotPlainError(Exception):
    """The quick reader met something that needs the checking reader's located message."""


def _load_plain_csv(text: str, source: str, uniform: bool = True) -> Trace | None:
    """The trace of a well-formed CSV read in one vectorised pass, or None for anything else.

    Applies only when the first line is a valid header and every other line holds one
    finite number per column (empty lines allowed); anything else (a bad cell, a ragged row,
    a non-uniform t) returns None so that the checking reader can locate the problem.
    """
    first, _, body = text.partition("\n")
    header = [c.strip() for c in next(csv.reader([first]), [])]
    if not header or not all(header) or len(set(header)) != len(header) or not body.strip():
        return None
    try:
        table = np.loadtxt(
            body.splitlines(), delimiter=",", comments=None, dtype=np.float64, ndmin=2
        )
    except ValueError:
        return None
    if table.shape[1] != len(header) or not np.all(np.isfinite(table)):
        return None
    columns = np.ascontiguousarray(table.T)
    signals = {name: columns[j] for j, name in enumerate(header)}
    dt = None
    if "t" in signals:

        def not_plain(message: str, row: int) -> _NotPlainError:
            return _NotPlainError(message)

        try:
            dt = _uniform_step(signals["t"], not_plain, uniform)
        except _NotPlainError:
            return None
    return Trace(signals, dt, source)


def _load_checked_csv(text: str, source: str, uniform: bool = True) -> Trace:
    """Read a CSV cell by cell, raising a located SpecError at the first bad input."""
    lines = text.splitlines()
    # rows with the physical line each starts on: a quoted cell may span lines
    rows: list[list[str]] = []
    starts: list[int] = []
    reader = csv.reader(lines)
    read = 0
    while True:
        try:
            row = next(reader)
        except StopIteration:
            break
        except csv.Error as err:
            raise SpecError(f"malformed CSV: {err}", text=text, line=reader.line_num,
                            column=1, source=source) from None
        rows.append(row)
        starts.append(read + 1)
        read = reader.line_num

    def error(message: str, line: int, column: int = 1) -> SpecError:
        return SpecError(message, text=text, line=line, column=column, source=source)

    header_at = next((i for i, r in enumerate(rows) if any(c.strip() for c in r)), None)
    if header_at is None:
        raise SpecError("the trace file is empty: it needs a header row and samples",
                        source=source)
    header = [c.strip() for c in rows[header_at]]
    head_line = starts[header_at]
    for j, name in enumerate(header):
        if not name:
            raise error(
                "empty column name in the header", head_line, _column(lines[head_line - 1], j)
            )
        if header.index(name) != j:
            raise error(f"column '{name}' appears twice in the header", head_line,
                        _column(lines[head_line - 1], j))
    values: list[list[float]] = []
    line_of_sample: list[int] = []
    for i in range(header_at + 1, len(rows)):
        row = rows[i]
        line = starts[i]
        if not any(c.strip() for c in row):
            continue
        if len(row) != len(header):
            raise error(f"row has {len(row)} values but the header names {len(header)} columns",
                        line)
        parsed = []
        for j, cell in enumerate(row):
            try:
                value = float(cell)
            except ValueError:
                raise error(f"'{clip_quote(cell.strip())}' in column '{header[j]}' is not a "
                            "number", line, _column(lines[line - 1], j)) from None
            if not math.isfinite(value):
                raise error(f"column '{header[j]}' holds {clip_quote(cell.strip())}; values "
                            "must be finite", line, _column(lines[line - 1], j))
            parsed.append(value)
        values.append(parsed)
        line_of_sample.append(line)
    if not values:
        raise error("the trace has a header but no samples", head_line)
    table = np.asarray(values, dtype=float)
    signals = {name: table[:, j] for j, name in enumerate(header)}
    dt = None
    if "t" in signals:
        dt = _uniform_step(signals["t"], lambda msg, k: error(msg, line_of_sample[k]), uniform)
    return Trace(signals, dt, source)


def _uniform_step(
    t: np.ndarray, error: Callable[[str, int], Exception], strict: bool = True
) -> float | None:
    """The sample time of a uniformly spaced, increasing t column; errors name the bad row.

    With ``strict=False`` a non-uniform (but increasing) column gives None instead of an error.
    """
    if t.shape[0] < 2:
        return None
    steps = np.diff(t)
    if np.any(steps <= 0):
        bad = int(np.argmax(steps <= 0)) + 1
        raise error("the t column must increase from row to row", bad)
    typical = _median(steps)
    tol = 1e-6 * typical + 1e-9 * float(np.max(np.abs(t)))
    off = np.abs(steps - typical) > tol
    if np.any(off):
        if not strict:
            return None
        bad = int(np.argmax(off)) + 1
        raise error(
            f"the t column is not uniformly spaced (a step of {steps[bad - 1]:g} s here, "
            f"{typical:g} s elsewhere); resample it onto a uniform grid first (stlplan eval "
            "--resample previous, a zero-order hold, or --resample linear)",
            bad,
        )
    return float((t[-1] - t[0]) / (t.shape[0] - 1))


def _median(x: np.ndarray) -> float:
    """np.median of a non-empty 1-D array, without np.median's import of numpy.ma."""
    k = x.shape[0] // 2
    if x.shape[0] % 2:
        return float(np.partition(x, k)[k])
    part = np.partition(x, (k - 1, k))
    return float((part[k - 1] + part[k]) / 2)


def _column(line: str, index: int) -> int:
    """1-based column where the ``index``-th comma-separated cell of ``line`` starts."""
    col = 0
    for _ in range(index):
        nxt = line.find(",", col)
        if nxt < 0:
            return col + 1
        col = nxt + 1
    while col < len(line) and line[col] == " ":
        col += 1
    return col + 1
