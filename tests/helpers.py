"""Helpers shared by the test modules (which never import each other): small missions, CLI
runners and reference checks. Fixtures live in ``conftest.py``."""

from __future__ import annotations

import inspect
from typing import Any

import numpy as np
from typer.testing import CliRunner

from stlcg_cli.cli.app import app

# ------------------------------------------------------------------------- small missions

SMALL = """
name: small-reach
dynamics: {model: single-integrator}
time: {horizon: 2.0, dt: 0.25}
signals: {d: "norm(px - 1, py)"}
spec: "F (G (d <= 0.3))"
design:
  kind: open-loop
  input_bounds: {vx: [-1.5, 1.5], vy: [-1.5, 1.5]}
  init: {u: [0.0, 0.0]}
exogenous:
  initial_state: {px: {lo: -0.2, hi: 0.2, nominal: -0.2}, py: [-0.2, 0.2]}
planner:
  {initial_examples: 4, max_rounds: 6, smoothing: 200, inner_iterations: 300,
   objective: soft-worst}
"""

REACH_AVOID = """
name: reach-avoid-mini
dynamics: {model: single-integrator}
time: {horizon: 3.0, dt: 1.0}
signals:
  goal: "norm(px - 2, py)"
  post: "norm(px - 1, py)"
spec: "F (goal <= 0.5) and G (post >= 0.4)"
design:
  kind: open-loop
  input_bounds: {vx: [-1, 1], vy: [-1, 1]}
exogenous:
  initial_state: {px: [-0.05, 0.05], py: [-0.05, 0.05]}
"""

CERTIFY_MISSION = """
name: go-right
dynamics: {model: single-integrator}
time: {horizon: 1.0, dt: 0.25}
signals: {d: "norm(px - 1, py)"}
formulas:
  arrive: "F (G (d <= 0.5))"
spec: "arrive"
design:
  kind: open-loop
  input_bounds: {vx: [-2, 2], vy: [-2, 2]}
exogenous:
  initial_state: {px: [-0.1, 0.1], py: [-0.1, 0.1]}
"""

DUBINS_SHORT = """
name: dubins-short
dynamics: {model: dubins}
time: {horizon: 1.0, dt: 0.1}
signals: {r: "norm(x, y)"}
spec: "F (r <= 2)"
design:
  kind: open-loop
  input_bounds: {v: [0.1, 0.5], omega: [-1, 1]}
exogenous:
  initial_state: {x: [-1.25, -1.15], y: [-1.55, -1.45], heading: [1.3, 1.8]}
  disturbance: {wx: 0.02, wy: 0.02}
"""


# ---------------------------------------------------------------------------- CLI runners


def cli_runner(**kwargs: Any) -> CliRunner:
    """A CliRunner that keeps stderr apart from stdout (click < 8.2 mixes them by default)."""
    if "mix_stderr" in inspect.signature(CliRunner.__init__).parameters:
        kwargs["mix_stderr"] = False
    return CliRunner(**kwargs)


def run_cli(*args: object) -> Any:
    """Run ``stlplan ARGS`` in-process (stderr mixed into ``output``); never a traceback."""
    result = CliRunner().invoke(app, [str(a) for a in args])
    assert "Traceback" not in result.output, result.output
    return result


def invoke(*args: str, **kwargs: Any) -> Any:
    """Run ``stlplan ARGS`` with stdout and stderr apart; never a traceback, only SystemExit."""
    result = cli_runner(**kwargs).invoke(app, list(args))
    assert "Traceback" not in result.stdout
    assert "Traceback" not in result.stderr
    if result.exception is not None:
        assert isinstance(result.exception, SystemExit), repr(result.exception)
    return result


def invoke_eval(*args: str) -> Any:
    """``invoke("eval", *args)``."""
    return invoke("eval", *args)


# ------------------------------------------------------------------------ reference checks

RTOL = 1e-9  # trace comparisons: float64 rounding only
ATOL = 1e-12

def assert_trace_equal(got, want, what: str = "") -> None:
    """Equal up to float64 rounding; infinities must match exactly (sign included)."""
    got = np.asarray(got)
    want = np.asarray(want, dtype=np.float64)
    assert got.shape == want.shape, f"{what}: shape {got.shape}, expected {want.shape}"
    assert not np.isnan(got).any(), f"{what}: NaN in {got}"
    np.testing.assert_allclose(got, want, rtol=RTOL, atol=ATOL, err_msg=what)


# ------------------------------------------------------------------- the MILP encoding


def pinned_encoder(signals: dict[str, np.ndarray], dt: float, box: float = 3.0, facets=16):
    """An encoder over variables that equality rows pin to the trace (bounds stay wide)."""
    from stlcg_cli.mip import Bounded, LinExpr, Milp, StlEncoder

    milp = Milp()
    n = len(next(iter(signals.values())))
    columns: dict[str, list[Bounded | float]] = {}
    for name, values in signals.items():
        cells: list[Bounded | float] = []
        for v in values:
            j = milp.var(-box, box)
            milp.equal(LinExpr.var(j), float(v))
            cells.append(Bounded(LinExpr.var(j), -box, box))
        columns[name] = cells
    columns["t"] = [k * dt for k in range(n)]
    return milp, StlEncoder(milp, columns, {}, n, dt, facets=facets)


def solve_top(milp: Any, value: Any) -> float:
    """Maximise an encoded value (a constant, or the min of bounded expressions)."""
    from stlcg_cli.mip import LinExpr, value_at

    if isinstance(value, float):
        return value
    r = milp.var()
    for b in value:
        milp.at_most(LinExpr.var(r) - b.expr)
    milp.set_objective(LinExpr.var(r))
    sol = milp.solve(time_limit=30, feasibility_tolerance=1e-9, relative_gap=1e-9)
    assert sol.status == "optimal", sol.status
    assert value_at(value, sol.values) >= sol.values[r] - 1e-6
    return float(sol.values[r])
