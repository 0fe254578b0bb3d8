"""``robustness``: the Python API's one-call evaluation, exact in NumPy or smooth in JAX.

Exact robustness of concrete signals (NumPy arrays, lists, concrete JAX arrays) needs no
compilation, so it runs in :mod:`stlcg_cli.stl.numpy_eval` and JAX is never imported. Smooth
robustness goes to :mod:`stlcg_cli.stl.compile`. Neither path takes JAX tracers (signals are
converted with ``np.asarray``); inside ``jax.jit`` or ``jax.grad`` use ``compile_formula``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Literal, overload

from ..arrays import FloatArray
from . import ast
from .numpy_eval import robustness_trace
from .parser import parse_formula


@overload
def robustness(
    formula: ast.Formula | str,
    signals: Mapping[str, object],
    dt: float,
    *,
    smoothing: float | None = None,
    at: Literal["start"] = "start",
) -> float: ...
@overload
def robustness(
    formula: ast.Formula | str,
    signals: Mapping[str, object],
    dt: float,
    *,
    smoothing: float | None = None,
    at: Literal["all"],
) -> FloatArray: ...
@overload
def robustness(
    formula: ast.Formula | str,
    signals: Mapping[str, object],
    dt: float,
    *,
    smoothing: float | None = None,
    at: str,
) -> float | FloatArray: ...
def robustness(
    formula: ast.Formula | str,
    signals: Mapping[str, object],
    dt: float,
    *,
    smoothing: float | None = None,
    at: str = "start",
) -> float | FloatArray:
    """Robustness of ``formula`` on a trace of named signals sampled every ``dt`` seconds.

    Returns a float at t = 0 (``at="start"``) or the robustness trace as a NumPy array
    (``at="all"``). ``smoothing=k`` selects the smooth semantics (computed with JAX); the
    exact semantics is computed in float64 NumPy.
    """
    if smoothing is not None:
        from .compile import robustness as jax_robustness

        return jax_robustness(formula, signals, dt, smoothing=smoothing, at=at)
    text = formula if isinstance(formula, str) else None
    if isinstance(formula, str):
        formula = parse_formula(formula)
    if at not in ("start", "all"):
        raise ValueError(f"at must be 'start' or 'all', got {at!r}")
    out = robustness_trace(formula, signals, dt, text=text)
    return float(out[0]) if at == "start" else out
