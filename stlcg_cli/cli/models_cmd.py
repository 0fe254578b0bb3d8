"""`stlplan models`: every registered dynamics model with its names and parameters."""

from __future__ import annotations

import json
import warnings
from typing import Annotated

import typer

from .exits import handle_errors


@handle_errors
def models(
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON list.")] = False,
) -> None:
    """List the dynamics models (built-ins and plugins) with states, inputs and parameters."""
    from ..dynamics.registry import PluginWarning, all_models

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PluginWarning)
        found = all_models()
    for w in caught:
        typer.echo(f"warning: {w.message}", err=True)
    if as_json:
        print(json.dumps([
            {
                "id": m.id,
                "summary": m.summary,
                "states": list(m.states),
                "inputs": list(m.inputs),
                "disturbances": list(m.disturbances),
                "disturbance": m.disturbance_doc,
                "params": dict(m.params),
                "linear": m.linear is not None,
            }
            for m in found
        ], indent=2))
        return
    for m in found:
        print(f"{m.id}: {m.summary}")
        print(f"  states:       {', '.join(m.states)}")
        print(f"  inputs:       {', '.join(m.inputs)}")
        dist = f" ({m.disturbance_doc})" if m.disturbance_doc else ""
        print(f"  disturbances: {', '.join(m.disturbances)}{dist}")
        if m.params:
            print("  params:")
            for name, value in m.params.items():
                doc = m.param_docs.get(name, "")
                print(f"    {name} = {value:g}" + (f"  {doc}" if doc else ""))
        else:
            print("  params:       (none)")
