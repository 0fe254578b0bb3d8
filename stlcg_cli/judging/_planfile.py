"""Plan files: the JSON record of a planning run, and reading one back with validation.

A plan embeds its mission (YAML text plus sha256), so it can be replayed, falsified and
verified on its own. JSON has no NaN or Infinity: such values are written as null, with the
reason beside them.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..errors import SpecError
from ..io import dumps, finite_or_none, parse_json, read_text_file
from ..mission.loader import parse_mission
from ..mission.model import Mission
from ..mission.spaces import design_space, exogenous_space
from ..planning import PlanResult, settings_dict
from ..problem import FalsifyResult

SCHEMA_VERSION = 1


def mission_digest(text: str) -> str:
    """sha256 of the mission's YAML text."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _chi_dict(names: tuple[str, ...], chi: np.ndarray) -> dict[str, float]:
    return {n: float(v) for n, v in zip(names, chi)}


def plan_document(result: PlanResult) -> dict[str, Any]:
    """The plan file's content (plain JSON data)."""
    mission = result.mission
    space = exogenous_space(mission)
    worst = result.worst
    doc = {
        "schema_version": SCHEMA_VERSION,
        "tool": {"name": "stlplan", "version": __version__},
        "mission": {
            "name": mission.name,
            "source": mission.source,
            "sha256": mission_digest(mission.text),
            "text": mission.text,
        },
        "method": result.settings.method,
        "settings": settings_dict(result.settings),
        "seed": result.seed,
        "status": result.status,
        "theta": {k: np.asarray(v).tolist() for k, v in result.theta.items()},
        "examples": {
            "names": list(space.names),
            "values": result.examples.tolist(),
            "counterexample": result.counterexample.tolist(),
        },
        "history": [
            {
                "round": h.round,
                "objective": finite_or_none(h.objective),
                "examples": h.examples,
                "worst_chi": h.worst_chi.tolist(),
                "worst_rho_exact": finite_or_none(h.worst_rho),
                "worst_rho_smooth": finite_or_none(h.worst_rho_smooth),
                "worst_margin": finite_or_none(h.worst_margin),
                "seconds": h.seconds,
            }
            for h in result.history
        ],
        "worst_case": {
            "chi": _chi_dict(space.names, worst.chi),
            "rho_exact": finite_or_none(worst.rho),
            "rho_smooth": finite_or_none(worst.rho_smooth),
            "formulas": {
                n: finite_or_none(v) for n, v in zip(mission.formulas, result.worst_formulas)
            },
            "evaluated": worst.evaluated,
            "note": None if math.isfinite(worst.rho) else f"robustness is {worst.rho}",
        },
        "nominal": {
            "rho_exact": finite_or_none(result.rho_nominal),
            "effort": result.effort_nominal,
        },
        "constraints": constraints_document(mission, worst),
        "cost": {k: finite_or_none(v) for k, v in result.cost.items()},
        "timings": {
            "compile_s": result.compile_seconds,
            "optimise_s": result.optimise_seconds,
            "total_s": result.total_seconds,
        },
        "notes": result.notes,
    }
    if result.mip is not None:
        doc["mip"] = result.mip.as_dict()
    if result.search is not None:
        doc["search"] = result.search.as_dict()
    if result.bound is not None:
        doc["upper_bound"] = result.bound.as_dict()
    return doc


def constraints_document(mission: Mission, worst: FalsifyResult) -> dict[str, Any]:
    """Per hard constraint: its definition, the worst margin the adversary found, where (chi,
    time, step), whether it held, and its margin at the nominal chi."""
    names = exogenous_space(mission).names
    out: dict[str, Any] = {}
    for i, (name, c) in enumerate(mission.constraints.items()):
        margin = float(worst.constraint_margins[i])
        step = int(worst.constraint_steps[i])
        out[name] = {
            "expr": c.text,
            "bounds": [c.lo, c.hi],
            "window": None if c.window is None else [finite_or_none(v) for v in c.window],
            "worst_margin": finite_or_none(margin),
            "satisfied": bool(margin >= 0),
            "chi": _chi_dict(names, worst.constraint_chis[i]),
            "time": step * mission.dt,
            "step": step,
            "nominal_margin": finite_or_none(float(worst.constraints_nominal[i])),
        }
    return out


def write_plan(result: PlanResult, path: str | Path) -> None:
    """Write the plan file atomically."""
    from ..io import write_atomic

    write_atomic(path, dumps(plan_document(result)))


@dataclass(frozen=True)
class LoadedPlan:
    """A plan file read back: its mission, theta and the whole document (its optional parts
    checked: ``settings``, ``worst_case`` and ``mission.source``). ``worst_chi`` is the
    worst case the planner recorded, in the exogenous space's order (None if the file has
    none)."""

    mission: Mission
    theta: dict[str, np.ndarray]
    document: dict[str, Any]
    source: str
    worst_chi: np.ndarray | None = None


def _theta_array(raw: object, shape: tuple[int, ...], where: str) -> np.ndarray:
    """A theta array of ``shape`` from JSON: nested lists of finite numbers, nothing else
    (no strings, booleans or nulls that NumPy would quietly turn into numbers)."""
    try:
        cells = np.asarray(raw, dtype=object)
    except (TypeError, ValueError):  # ragged lists
        raise SpecError(f"{where} is not an array of shape {shape}") from None
    if cells.shape != shape:
        raise SpecError(f"{where} has shape {cells.shape}, the mission needs {shape}")
    value = np.empty(shape, dtype=float)
    for index, cell in np.ndenumerate(cells):
        at = "".join(f"[{i}]" for i in index)
        if isinstance(cell, bool) or not isinstance(cell, (int, float)):
            raise SpecError(f"{where}{at} must be a number, got {json.dumps(cell)[:40]}")
        try:
            value[index] = float(cell)
        except OverflowError:  # an integer too large for a float
            raise SpecError(f"{where}{at} is too large to represent") from None
        if not np.isfinite(value[index]):
            raise SpecError(f"{where}{at} is {cell}, not a finite number")
    return value


def _check_in_box(value: np.ndarray, lower: np.ndarray, upper: np.ndarray, where: str) -> None:
    """Refuse a theta outside the mission's design box (beyond a rounding tolerance)."""
    slack = 1e-9 * np.maximum(1.0, np.abs(np.where(np.isfinite(lower), lower, 0.0)))
    below = value < lower - slack
    slack = 1e-9 * np.maximum(1.0, np.abs(np.where(np.isfinite(upper), upper, 0.0)))
    above = value > upper + slack
    bad = np.argwhere(below | above)
    if bad.size:
        index = tuple(int(i) for i in bad[0])
        at = "".join(f"[{i}]" for i in index)
        raise SpecError(f"{where}{at} = {value[index]:g} is outside the mission's design box "
                        f"[{lower[index]:g}, {upper[index]:g}]")


def load_plan(path: str | Path) -> LoadedPlan:
    """Read and check a plan file; SpecError (exit 2) for anything corrupt or inconsistent."""
    path = Path(path)
    source = str(path)
    text = read_text_file(path, "plan file")
    doc = parse_json(text, source, "plan file")
    if not isinstance(doc, dict) or "schema_version" not in doc:
        raise SpecError(f"{source}: not a stlplan plan file (no schema_version)")
    if doc["schema_version"] != SCHEMA_VERSION:
        raise SpecError(f"{source}: plan schema version {doc['schema_version']!r} is not "
                        f"supported (this stlplan reads version {SCHEMA_VERSION})")
    try:
        embedded = doc["mission"]["text"]
        digest = doc["mission"]["sha256"]
        theta_doc = doc["theta"]
    except (KeyError, TypeError):
        raise SpecError(f"{source}: the plan file lacks its mission or theta") from None
    if not isinstance(embedded, str) or mission_digest(embedded) != digest:
        raise SpecError(f"{source}: the embedded mission does not match its sha256; the plan "
                        "file was edited or corrupted")
    written_from = doc["mission"].get("source")
    if written_from is not None and not isinstance(written_from, str):
        raise SpecError(f"{source}: mission.source must be the mission file's path (a string)"
                        f" or null, got {json.dumps(written_from)[:40]}")
    _check_settings(doc.get("settings"), source)
    mission = parse_mission(embedded, f"{source} (embedded mission)")
    space = design_space(mission)
    theta: dict[str, np.ndarray] = {}
    if not isinstance(theta_doc, dict) or set(theta_doc) != set(space.init):
        raise SpecError(f"{source}: theta must hold exactly {', '.join(space.init)}")
    for key, expected in space.init.items():
        value = _theta_array(theta_doc[key], expected.shape, f"{source}: theta['{key}']")
        _check_in_box(value, space.lower[key], space.upper[key], f"{source}: theta['{key}']")
        theta[key] = value
    worst = _worst_chi(doc.get("worst_case"), exogenous_space(mission).names, source)
    return LoadedPlan(mission, theta, doc, source, worst)


def _check_settings(settings: object, source: str) -> None:
    """The plan's settings block, as far as the commands read it: a mapping whose smoothing
    (the k the plan was optimised with) is a number in (0, SMOOTHING_MAX]."""
    from ..limits import SMOOTHING_MAX

    if settings is None:
        return
    if not isinstance(settings, dict):
        raise SpecError(f"{source}: settings must be a mapping of the planner's settings, got "
                        f"{json.dumps(settings)[:40]}")
    k = settings.get("smoothing")
    if k is None:
        return
    if (isinstance(k, bool) or not isinstance(k, (int, float))
            or not 0 < float(k) <= SMOOTHING_MAX):
        raise SpecError(f"{source}: settings.smoothing must be a number in "
                        f"(0, {SMOOTHING_MAX:g}] (the smooth semantics' k), got "
                        f"{json.dumps(k)[:40]}")


def _worst_chi(worst: object, names: tuple[str, ...], source: str) -> np.ndarray | None:
    """The recorded worst case's chi, checked: every exogenous name, a finite number each."""
    if worst is None:
        return None
    chi = worst.get("chi") if isinstance(worst, dict) else None
    if not isinstance(chi, dict):
        raise SpecError(f"{source}: worst_case must be a mapping with a chi mapping (as "
                        "`stlplan plan` writes it)")
    missing = [n for n in names if n not in chi]
    if missing:
        raise SpecError(f"{source}: worst_case.chi lacks {', '.join(missing[:5])}")
    out = np.empty(len(names))
    for i, name in enumerate(names):
        value = chi[name]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SpecError(f"{source}: worst_case.chi['{name}'] must be a number, got "
                            f"{json.dumps(value)[:40]}")
        try:
            out[i] = float(value)
        except OverflowError:
            raise SpecError(f"{source}: worst_case.chi['{name}'] is too large") from None
        if not np.isfinite(out[i]):
            raise SpecError(f"{source}: worst_case.chi['{name}'] is not a finite number")
    return out
