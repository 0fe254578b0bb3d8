"""`stlplan check SPEC`: parse a spec and describe it."""

from __future__ import annotations

import json
import math
from typing import Annotated

import typer

from ..errors import SpecError
from ..stl.analysis import future_horizon, past_horizon, signal_names
from ..stl.printer import format_formula, format_number
from .exits import handle_errors
from .specs import load_spec, load_spec_in_mission


@handle_errors
def check(
    spec: Annotated[str | None, typer.Argument(
        help="The STL spec, or @FILE to read it from a file (default with --mission: the "
        "mission's spec).")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON object.")] = False,
    mission: Annotated[str | None, typer.Option(
        "--mission", help="A mission file: validate it, and read SPEC with its named formulas, "
        "regions and groups.")] = None,
) -> None:
    """Parse SPEC; print it normalised, with its horizon and signal names. Exit 2 if invalid."""
    if mission is not None:
        formula = load_spec_in_mission(spec, mission)
    elif spec is None:
        raise SpecError("give a SPEC to check (or --mission FILE)")
    else:
        formula, _, _ = load_spec(spec)
    future, past = future_horizon(formula), past_horizon(formula)
    names = signal_names(formula)
    if as_json:
        print(json.dumps({
            "formula": format_formula(formula),
            "signals": names,
            "future_horizon": None if math.isinf(future) else future,
            "future_horizon_unbounded": math.isinf(future),
            "past_horizon": None if math.isinf(past) else past,
            "past_horizon_unbounded": math.isinf(past),
        }, indent=2))
        return
    print(format_formula(formula))
    print(f"signals: {', '.join(names) if names else '(none)'}")
    print(f"horizon: {_seconds(future)} into the future, {_seconds(past)} into the past")


def _seconds(value: float) -> str:
    return "unbounded" if math.isinf(value) else f"{format_number(value)} s"
