"""`stlplan simulate MISSION`: run the design under given exogenous parameters."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, TypedDict

import numpy as np
import typer

from ..errors import SpecError
from ._common import parse_assignments, read_chi_file
from .exits import OK, VIOLATED, handle_errors

if TYPE_CHECKING:
    from ..mission.model import Mission
    from ..mission.spaces import ExogenousSpace


@handle_errors
def simulate(
    mission_file: Annotated[Path, typer.Argument(metavar="MISSION_OR_PLAN", help="Mission "
                            "YAML file, or a plan file (JSON) to replay its theta.")],
    chi: Annotated[list[str] | None, typer.Option("--chi", help="NAME=VALUE for an exogenous "
                   "parameter (repeatable); others stay nominal.")] = None,
    chi_file: Annotated[Path | None, typer.Option("--chi-file", help="JSON list of objects "
                        "of exogenous values, simulated as one batch.")] = None,
    output: Annotated[Path | None, typer.Option("--output", "-o", help="Write the trajectories:"
                      " .csv for one chi, .json for any number.")] = None,
    allow_outside: Annotated[bool, typer.Option("--allow-outside", help="Accept values "
                             "outside their boxes.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")] = False,
) -> None:
    """Simulate a mission's initial design or a plan; report the exact robustness.

    Exit 0 if every simulated chi satisfies the spec and every hard constraint, 1 otherwise.
    """
    from ..jaxsetup import init_jax
    from ..mission.loader import load_mission
    from ..mission.spaces import chi_from_values, exogenous_space

    if output is not None:
        from ..io import check_output

        check_output(output, "trajectories",
                     inputs=[p for p in (mission_file, chi_file) if p])

    init_jax(x64=True)
    from ..mission.simulate import initial_theta, simulate, table_names

    if mission_file.suffix.lower() == ".json":
        import jax.numpy as jnp

        from ..judging import load_plan

        loaded = load_plan(mission_file)
        mission = loaded.mission
        theta = {k: jnp.asarray(v) for k, v in loaded.theta.items()}
    else:
        mission = load_mission(mission_file)
        theta = initial_theta(mission)

    space = exogenous_space(mission)
    overrides = parse_assignments(chi or [])
    rows = read_chi_file(chi_file) if chi_file else [{}]
    chis = np.stack([
        chi_from_values(space, {**row, **overrides}, allow_outside=allow_outside,
                        where=f"{chi_file}[{i}]" if chi_file else "--chi")
        for i, row in enumerate(rows)
    ])
    if output is not None and output.suffix.lower() not in (".csv", ".json"):
        raise SpecError(f"--output must end in .csv or .json, got {output}")
    if output is not None and output.suffix.lower() == ".csv" and len(chis) != 1:
        raise SpecError(f"a CSV holds one trajectory but {len(chis)} chi were given; "
                        "write .json instead")
    result = simulate(mission, theta, chis)
    for b, rho in enumerate(np.asarray(result["robustness"])):
        if math.isnan(float(rho)):
            from ..stl.diagnose import nan_error

            raise nan_error(mission.spec, np.asarray(result["table"][b]), table_names(mission),
                            mission.dt, what=f"the robustness of run {b}",
                            source=mission.source, definitions=mission.signals)
    runs = _runs(mission, space, chis, result, table_names(mission))
    if output is not None:
        from ..io import dumps, write_atomic

        if output.suffix.lower() == ".csv":
            write_atomic(output, _csv(runs[0]))
        else:
            write_atomic(output, dumps({"mission": mission.name, "source": mission.source,
                                        "dt": mission.dt, "runs": runs}))
    summary = [_Summary(robustness=r["robustness"], formulas=r["formulas"],
                        constraints=r["constraints"], satisfied=r["satisfied"],
                        effort=r["effort"], chi=_compact(r["chi"])) for r in runs]
    if as_json:
        from ..io import dumps

        print(dumps({"mission": mission.name, "runs": summary}), end="")
    else:
        for i, r in enumerate(summary):
            verdict = "satisfied" if r["satisfied"] else "violated"
            print(f"run {i}: robustness {_show(r['robustness'])} ({verdict}), "
                  f"effort {r['effort']:.6g}")
            for name, value in r["formulas"].items():
                print(f"  {_show(value):>12}  {name}")
            for name, value in r["constraints"].items():
                held = "holds" if value is None or value >= 0 else "VIOLATED"
                print(f"  {_show(value):>12}  constraint {name} ({held})")
    raise typer.Exit(OK if all(r["satisfied"] for r in runs) else VIOLATED)


def _compact(chi: dict[str, object]) -> dict[str, object]:
    """Disturbance channels that are constant over the steps shown as one number."""
    out: dict[str, object] = {}
    for key, value in chi.items():
        if isinstance(value, list) and value and all(v == value[0] for v in value):
            out[key] = value[0]
        else:
            out[key] = value
    return out


def _show(x: float | None) -> str:
    return "n/a" if x is None else f"{x:.6g}"


class _Summary(TypedDict):
    """One run as the summary shows it (chi compacted, no trajectories)."""

    robustness: float | None
    formulas: dict[str, float | None]
    constraints: dict[str, float | None]
    satisfied: bool
    effort: float
    chi: dict[str, object]


class _Run(TypedDict):
    """One simulated chi: its values, verdict, margins and trajectories (the JSON output)."""

    chi: dict[str, object]
    robustness: float | None
    satisfied: bool
    constraints: dict[str, float | None]
    formulas: dict[str, float | None]
    effort: float
    time: list[float]
    states: dict[str, list[float]]
    inputs: dict[str, list[float]]
    signals: dict[str, list[float]]


def _runs(
    mission: Mission,
    space: ExogenousSpace,
    chis: np.ndarray,
    result: Mapping[str, np.ndarray],
    names: list[str],
) -> list[_Run]:
    """Each run of a simulated batch, as the JSON output holds it."""
    model = mission.model
    head = len(space.state_index) + len(space.param_names)
    channels = space.components()[head:]
    runs: list[_Run] = []
    for b, chi in enumerate(chis):
        values: dict[str, object] = {n: float(chi[i]) for i, n in enumerate(space.names[:head])}
        if channels:
            block = chi[head:].reshape(mission.steps, len(channels))
            for j, c in enumerate(channels):
                values[c] = block[:, j].tolist()
        table = result["table"][b]
        rho = float(result["robustness"][b])
        cons = result["constraints"][b]
        runs.append({
            "chi": values,
            "robustness": rho if math.isfinite(rho) else None,
            "satisfied": bool(rho > 0) and bool((cons >= 0).all()),
            "constraints": {n: float(v) if math.isfinite(v) else None
                            for n, v in zip(mission.constraints, cons)},
            "formulas": {n: float(v) if math.isfinite(v) else None
                         for n, v in zip(mission.formulas, result["formulas"][b])},
            "effort": float(result["effort"][b]),
            "time": table[:, names.index("t")].tolist(),
            "states": {s: result["states"][b][:, i].tolist() for i, s in enumerate(model.states)},
            "inputs": {u: result["inputs"][b][:, i].tolist() for i, u in enumerate(model.inputs)},
            "signals": {s: table[:, names.index(s)].tolist() for s in mission.signals},
        })
    return runs


def _csv(run: _Run) -> str:
    """One run's trajectories as CSV: t, then states, inputs and signals."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    columns = [("t", run["time"])]
    for group in (run["states"], run["inputs"], run["signals"]):
        columns.extend(group.items())
    writer.writerow([c for c, _ in columns])
    for i in range(len(run["time"])):
        writer.writerow([repr(float(values[i])) for _, values in columns])
    return buf.getvalue()
