"""load_trace_csv: good traces, and a located SpecError for every kind of bad input."""

from __future__ import annotations

import numpy as np
import pytest

from stlcg_cli import SpecError
from stlcg_cli.traces import Trace, load_trace_csv


def write(tmp_path, text: str, name: str = "trace.csv"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


# ----------------------------------------------------------------------------- good files


def test_with_time_column_infers_dt(tmp_path):
    path = write(tmp_path, "t,x,y\n0,1,2\n0.5,2,3\n1.0,3,4\n")
    trace = load_trace_csv(path)
    assert isinstance(trace, Trace)
    assert trace.dt == pytest.approx(0.5)
    assert list(trace.signals) == ["t", "x", "y"]
    np.testing.assert_array_equal(trace.signals["t"], [0.0, 0.5, 1.0])
    np.testing.assert_array_equal(trace.signals["x"], [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(trace.signals["y"], [2.0, 3.0, 4.0])
    assert trace.n_samples == 3
    assert trace.source == str(path)
    assert all(v.dtype == np.float64 for v in trace.signals.values())


def test_without_time_column_dt_is_none(tmp_path):
    trace = load_trace_csv(write(tmp_path, "x,y\n1,2\n2,3\n"))
    assert trace.dt is None
    assert list(trace.signals) == ["x", "y"]
    assert trace.n_samples == 2


def test_accepts_a_str_path(tmp_path):
    trace = load_trace_csv(str(write(tmp_path, "t,x\n0,1\n2,2\n")))
    assert trace.dt == pytest.approx(2.0)


def test_whitespace_blank_lines_and_number_formats(tmp_path):
    text = "\n\n t , speed \n0, -1.5\n\n0.1, 2e-3 \n0.2,  +4\n\n"
    trace = load_trace_csv(write(tmp_path, text))
    assert list(trace.signals) == ["t", "speed"]
    np.testing.assert_allclose(trace.signals["speed"], [-1.5, 2e-3, 4.0])
    assert trace.dt == pytest.approx(0.1)


def test_time_column_need_not_come_first_nor_start_at_zero(tmp_path):
    trace = load_trace_csv(write(tmp_path, "x,t\n1,10\n2,10.25\n3,10.5\n"))
    assert trace.dt == pytest.approx(0.25)


def test_float_noise_in_time_is_tolerated(tmp_path):
    rows = "\n".join(f"{i * 0.1!r},{i}" for i in range(50))  # 0.30000000000000004 etc.
    trace = load_trace_csv(write(tmp_path, "t,x\n" + rows + "\n"))
    assert trace.dt == pytest.approx(0.1)
    assert trace.n_samples == 50


def test_single_sample_with_time_column(tmp_path):
    trace = load_trace_csv(write(tmp_path, "t,x\n0,1\n"))
    assert trace.n_samples == 1
    assert trace.dt is None  # one sample says nothing about the step


def test_windows_line_endings(tmp_path):
    path = tmp_path / "crlf.csv"
    path.write_bytes(b"t,x\r\n0,1\r\n1,2\r\n")
    trace = load_trace_csv(path)
    assert trace.dt == pytest.approx(1.0)
    np.testing.assert_array_equal(trace.signals["x"], [1.0, 2.0])


# ----------------------------------------------------------------------------- errors


def load_error(tmp_path, text: str) -> SpecError:
    path = write(tmp_path, text)
    with pytest.raises(SpecError) as info:
        load_trace_csv(path)
    err = info.value
    assert err.source == str(path)
    return err


def test_missing_file(tmp_path):
    path = tmp_path / "nope.csv"
    with pytest.raises(SpecError, match="no such trace file") as info:
        load_trace_csv(path)
    assert str(path) in str(info.value)


def test_directory_is_not_a_trace(tmp_path):
    with pytest.raises(SpecError, match="is a directory, not a trace file"):
        load_trace_csv(tmp_path)


def test_undecodable_file(tmp_path):
    path = tmp_path / "bin.csv"
    path.write_bytes(b"t,x\n0,\xff\xfe\n")
    with pytest.raises(SpecError, match="cannot read trace file"):
        load_trace_csv(path)


@pytest.mark.parametrize("text", ["", "\n\n", "  \n , \n"])
def test_empty_file(tmp_path, text):
    err = load_error(tmp_path, text)
    assert "empty" in err.message


def test_header_only(tmp_path):
    err = load_error(tmp_path, "t,x\n\n")
    assert "header but no samples" in err.message
    assert (err.line, err.column) == (1, 1)


@pytest.mark.parametrize(
    ("text", "line", "column", "fragment"),
    [
        # ragged rows
        ("t,x\n0,1\n1,2,3\n", 3, 1, "row has 3 values but the header names 2 columns"),
        ("t,x,y\n0,1,2\n1,2\n", 3, 1, "row has 2 values but the header names 3 columns"),
        # cells that are not numbers: the column is where the cell starts
        ("t,x\n0,1\n1, abc\n", 3, 4, "'abc' in column 'x' is not a number"),
        ("t,x,y\n0,1,2\n1,2,\n", 3, 5, "'' in column 'y' is not a number"),
        ("t,x\noops,1\n", 2, 1, "'oops' in column 't' is not a number"),
        # non-finite cells
        ("t,x\n0,1\n1,nan\n", 3, 3, "column 'x' holds nan; values must be finite"),
        ("t,x\n0,1\n1, inf\n", 3, 4, "column 'x' holds inf; values must be finite"),
        ("t,x\n0,-inf\n", 2, 3, "column 'x' holds -inf"),
        ("t,x\n0,NaN\n", 2, 3, "holds NaN"),
        # the header
        ("t,x,x\n0,1,2\n", 1, 5, "column 'x' appears twice in the header"),
        ("t, x ,x\n0,1,2\n", 1, 7, "column 'x' appears twice in the header"),
        ("t,,x\n0,1,2\n", 1, 3, "empty column name in the header"),
        # time must increase uniformly
        ("t,x\n0,1\n1,2\n0.5,3\n", 4, 1, "the t column must increase"),
        ("t,x\n0,1\n1,2\n1,3\n", 4, 1, "the t column must increase"),
        ("t,x\n2,1\n1,2\n0,3\n", 3, 1, "the t column must increase"),
        # steps 1, 0.5, 1.5 (mean 1): the first irregular step ends on the row `1.5,3`
        ("t,x\n0,1\n1,2\n1.5,3\n3,4\n", 4, 1, "not uniformly spaced"),
    ],
)
def test_bad_traces_are_located(tmp_path, text, line, column, fragment):
    err = load_error(tmp_path, text)
    assert (err.line, err.column) == (line, column), str(err)
    assert fragment in err.message
    rendered = str(err).splitlines()
    assert rendered[0].startswith(f"{err.source}:{line}:{column}: ")
    assert rendered[1] == "    " + text.splitlines()[line - 1]
    assert rendered[2] == "    " + " " * (column - 1) + "^"


# ----------------------------------------------------------------------------- known defects


def test_non_uniform_time_points_at_the_irregular_step(tmp_path):
    """The error should name the row where the spacing changes.

    t = 0, 1, 2, 3, 5, 6: the odd step is 3 -> 5, i.e. the row `5,5` on line 6. Today every
    step is compared with the *mean* step (1.2 s), so the very first, perfectly regular step
    is blamed: line 3 with "step 1 s here, 1.2 s on average".
    """
    err = load_error(tmp_path, "t,x\n0,0\n1,1\n2,2\n3,3\n5,5\n6,6\n")
    assert "not uniformly spaced" in err.message
    assert err.line == 6, str(err)


def test_time_error_line_counts_blank_lines(tmp_path):
    """A blank line before the bad row must not shift the reported line.

    Lines: 1 `t,x`, 2 `0,1`, 3 blank, 4 `1,2`, 5 `0.5,3` (t decreases here). The t-column
    check computes the line as header + 2 + sample index, which ignores skipped blank lines
    and reports line 4.
    """
    err = load_error(tmp_path, "t,x\n0,1\n\n1,2\n0.5,3\n")
    assert "must increase" in err.message
    assert err.line == 5, str(err)


# ----------------------------------------------------------------------------- quick reader

_QUICK_CASES = [
    "t,x,y\n0,1,2\n0.5,2,1\n1.0,3,0\n",
    "x\n1\n2\n3\n",
    " t , x \n0 , 1e-3\n\n1,-2.5\n2,+3\n",  # spaces, an empty line, signs, exponents
    "t,x\r\n0,1\r\n1,2\r\n",
    "t,x\n0,1\n  \n1,2\n",  # a whitespace-only line: only the checking reader skips it
    "\nt,x\n0,1\n1,2\n",  # a blank line before the header
    "t,x\n0,1\n1,nan\n",
    "t,x\n0,1\n1,2,3\n",
    "t,x\n0,1\n1,\n",
    "t,t\n0,1\n",
    "t,,x\n0,1,2\n",
    "t,x\n0,1\n1,2\n1.5,3\n",
    "t,x\n",
    'x,y\n"1",2\n',
]


@pytest.mark.parametrize("text", _QUICK_CASES)
def test_quick_reader_agrees_with_checking_reader(text):
    """Whatever the vectorised reader accepts, the cell-by-cell reader reads identically;
    whatever it declines, load_trace_csv answers as the checking reader does."""
    from stlcg_cli.traces import _load_checked_csv, _load_plain_csv

    try:
        checked = _load_checked_csv(text, "f.csv")
    except SpecError as err:
        checked = err
    quick = _load_plain_csv(text, "f.csv")
    if quick is None:
        return
    assert not isinstance(checked, SpecError), f"quick reader accepted bad input: {checked}"
    assert list(quick.signals) == list(checked.signals)
    assert quick.dt == checked.dt
    for name in quick.signals:
        np.testing.assert_array_equal(quick.signals[name], checked.signals[name])


def test_quick_reader_takes_a_large_plain_trace(tmp_path):
    rng = np.random.default_rng(0)
    n = 20_000
    x = rng.normal(size=n)
    body = "\n".join(f"{0.1 * i:.1f},{float(v)!r}" for i, v in enumerate(x))
    path = tmp_path / "big.csv"
    path.write_text("t,x\n" + body + "\n", encoding="utf-8")
    from stlcg_cli.traces import _load_plain_csv

    quick = _load_plain_csv(path.read_text(encoding="utf-8"), str(path))
    assert quick is not None
    trace = load_trace_csv(path)
    np.testing.assert_array_equal(trace.signals["x"], x)
    assert trace.dt == pytest.approx(0.1)
