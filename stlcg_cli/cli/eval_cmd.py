"""`stlplan eval SPEC --trace FILE`: robustness of a spec on a recorded trace."""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Mapping
from enum import Enum
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from ..errors import SpecError, did_you_mean, printable
from ..stl import ast
from ..stl.analysis import signal_names
from ..stl.printer import format_formula, format_number
from ..traces import load_trace_csv
from ._common import load_spec, warn_traps
from .exits import OK, VIOLATED, handle_errors


class At(str, Enum):
    start = "start"
    all = "all"


class Resample(str, Enum):
    refuse = "refuse"
    previous = "previous"
    linear = "linear"

_RULE_NAMES = {Resample.previous: "zero-order hold", Resample.linear: "linear interpolation"}


def _infinite_note(x: float) -> str | None:
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "+inf" if x > 0 else "-inf"
    return None


@handle_errors
def eval_(
    spec: Annotated[str, typer.Argument(help="The STL spec, or @FILE to read it from a file.")],
    trace: Annotated[Path, typer.Option("--trace", help="CSV file: header, then one row per "
                                        "sample; a t column gives dt.")],
    dt: Annotated[float | None, typer.Option("--dt", help="Sample time in seconds (needed "
                                             "when the CSV has no t column).")] = None,
    smoothing: Annotated[float | None, typer.Option("--smoothing", "-k", help="Smooth "
                         "semantics with this k (default: exact).")] = None,
    at: Annotated[At, typer.Option("--at", help="Robustness at t = 0 (start) or at every "
                                   "sample (all).")] = At.start,
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON object.")] = False,
    resample: Annotated[Resample, typer.Option(
        "--resample", help="A t column that is not uniformly spaced: refuse it (exit 2, naming "
        "the first bad row), or resample it onto a uniform grid of step --dt (default: the "
        "median spacing) by zero-order hold (previous: the last sample at or before each "
        "grid time, the monitoring convention) or linear interpolation.")] = Resample.refuse,
) -> None:
    """Robustness of SPEC on a CSV trace. Exit 0 if satisfied (rho > 0 at t = 0), 1 if not."""
    formula, text, source = load_spec(spec)
    warn_traps(formula, text, source)
    resampled = None
    if resample is Resample.refuse:
        data = load_trace_csv(trace)
    else:
        from ..resampling import resample_trace

        if dt is not None and not (dt > 0 and math.isfinite(dt)):
            raise SpecError(f"--dt must be a positive number, got {dt:g}")
        resampled = resample_trace(load_trace_csv(trace, uniform=False), resample.value, dt)
        data = resampled.trace
        if not as_json:
            shown = printable(data.source, lines=False)
            print(f"note: resampled {resampled.samples_in} samples of {shown} onto "
                  f"{data.n_samples} at dt = {resampled.dt:g} s ({_RULE_NAMES[resample]})",
                  file=sys.stderr)
    dt = _resolve_dt(dt, data.dt, data.source, data.n_samples)
    names = signal_names(formula)
    missing = [n for n in names if n not in data.signals]
    if missing:
        name = missing[0]
        columns = [c for c in data.signals if c != "t"] or list(data.signals)
        raise SpecError(
            f"the spec reads signal '{name}' but {data.source} has no such column"
            f"{did_you_mean(name, columns)}; its columns: {', '.join(data.signals)}"
        )
    if smoothing is not None:
        from ..limits import check_smoothing

        check_smoothing(smoothing)

    if smoothing is None:  # exact: NumPy, no JAX start-up or compilation
        from ..stl.numpy_eval import evaluate

        result = evaluate(formula, data.signals, dt, text=text, source=source)
        values = result.trace
        parts = [(format_formula(child), v) for child, v in result.parts]
    else:
        values, parts = _smooth_robustness(formula, data.signals, dt, smoothing, text, source)
    rho0 = float(values[0])
    if math.isnan(rho0):
        from ..stl.diagnose import nan_error
        from ..stl.numpy_eval import stack_signals

        raise nan_error(formula, stack_signals(data.signals, names), names, dt, text=text,
                        source=source)
    satisfied = rho0 > 0
    if as_json:
        from ..io import finite_or_none as json_value

        out: dict[str, object] = {
            "formula": format_formula(formula),
            "semantics": "exact" if smoothing is None else "smooth",
            "smoothing": smoothing,
            "dt": dt,
            "n_samples": data.n_samples,
            "robustness": json_value(rho0),
            "satisfied": satisfied,
            "subformulas": [
                {"formula": f, "robustness": json_value(v), "satisfied": v > 0,
                 **({"note": _infinite_note(v)} if _infinite_note(v) else {})}
                for f, v in parts
            ],
        }
        if _infinite_note(rho0):
            out["note"] = f"robustness is {_infinite_note(rho0)} (shown as null)"
        if resampled is not None:
            out["resampled"] = resampled.as_dict()
        if at is At.all:
            out["trace"] = [json_value(float(v)) for v in values]
            out["time"] = [i * dt for i in range(len(values))]
            out["samples"] = [
                {"t": i * dt, "robustness": json_value(float(v)), "satisfied": bool(v > 0)}
                for i, v in enumerate(values)
            ]
        print(json.dumps(out, indent=2))
    elif at is At.all:
        print("t,robustness")
        for i, v in enumerate(values):
            print(f"{format_number(i * dt)},{_show(float(v))}")
    else:
        verdict = "satisfied" if satisfied else "violated"
        print(f"{_show(rho0)}  ({verdict})")
        for f, v in parts:
            print(f"  {_show(v):>12}  {f}")
    raise typer.Exit(OK if satisfied else VIOLATED)


def _smooth_robustness(
    formula: ast.Formula,
    signals: Mapping[str, np.ndarray],
    dt: float,
    smoothing: float,
    text: str,
    source: str | None,
) -> tuple[np.ndarray, list[tuple[str, float]]]:
    """The smooth robustness trace and each top-level sub-formula's value at t = 0 (JAX)."""
    from ..jaxsetup import init_jax

    init_jax(x64=True)
    from ..stl.compile import compile_formula
    from ..stl.evaluate import robustness

    names = signal_names(formula)
    compile_formula(formula, names, dt, smoothing=smoothing, text=text, source=source)
    values = np.asarray(robustness(formula, signals, dt, smoothing=smoothing, at="all"))
    parts = [
        (format_formula(child), robustness(child, signals, dt, smoothing=smoothing))
        for child in ast.children(formula)
    ]
    return values, parts


def _show(x: float) -> str:
    return format_number(x) if math.isinf(x) else f"{x:.6g}"


def _resolve_dt(flag: float | None, from_file: float | None, source: str, n: int) -> float:
    if flag is not None:
        if not (flag > 0 and math.isfinite(flag)):
            raise SpecError(f"--dt must be a positive number, got {flag:g}")
        if from_file is not None and abs(flag - from_file) > 1e-6 * flag:
            raise SpecError(
                f"--dt {flag:g} disagrees with the t column of {source} (dt = {from_file:g})"
            )
        return flag
    if from_file is not None:
        return from_file
    if n == 1:
        raise SpecError(f"{source} has a single sample, which gives no sample time: give it "
                        "with --dt")
    raise SpecError(f"{source} has no t column: give the sample time with --dt")
