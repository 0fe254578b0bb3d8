"""`stlplan check SPEC...`: parse specs and validate mission files; describe each."""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import traceback
from pathlib import Path
from typing import Annotated, Any

import typer

from ..errors import SpecError, printable
from ..stl import ast
from ..stl.analysis import future_horizon, past_horizon, signal_names
from ..stl.printer import format_formula, format_number
from ._common import load_spec
from .ci import GithubOption, JunitOption, Reporter
from .exits import BAD_INPUT, OK, debug_enabled, handle_errors

MISSION_SUFFIXES = (".yaml", ".yml")
CLASSNAME = "stlplan.check"


def is_mission_argument(argument: str) -> bool:
    """Whether a check argument names a mission file (by its .yaml / .yml suffix)."""
    return not argument.startswith("@") and Path(argument).suffix.lower() in MISSION_SUFFIXES


@handle_errors
def check(
    specs: Annotated[list[str], typer.Argument(
        metavar="SPEC...", help="STL specs, @FILE to read one from a file, or mission files "
        "(.yaml / .yml: the whole mission is loaded and validated).")],
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON object (a list of them "
                                          "for several arguments).")] = False,
    junit: JunitOption = None,
    github: GithubOption = False,
) -> None:
    """Parse each SPEC or validate each mission file; print it normalised, with its horizon and
    signal names. Exit 2 if any is invalid (all are checked)."""
    reporter = Reporter("check", junit, github, as_json)
    reporter.check_target([s for s in specs if is_mission_argument(s)]
                          + [s[1:] for s in specs if s.startswith("@")])
    documents: list[dict[str, Any]] = []
    failed = False
    for argument in specs:
        try:
            if is_mission_argument(argument):
                doc = _check_mission(argument, reporter)
            else:
                doc = _check_spec(argument, reporter)
        except SpecError as err:
            if debug_enabled():
                traceback.print_exc()
            print(f"error: {printable(str(err))}", file=sys.stderr)
            failed = True
            _report_error(reporter, argument, err)
            continue
        documents.append(doc)
        if not as_json:
            _print_text(doc, several=len(specs) > 1)
    if as_json and documents:
        shown: Any = documents[0] if len(specs) == 1 else documents
        print(json.dumps(shown, indent=2))
    reporter.emit()
    raise typer.Exit(BAD_INPUT if failed else OK)


def _describe(formula: ast.Formula) -> dict[str, Any]:
    future, past = future_horizon(formula), past_horizon(formula)
    return {
        "formula": format_formula(formula),
        "signals": signal_names(formula),
        "future_horizon": None if math.isinf(future) else future,
        "future_horizon_unbounded": math.isinf(future),
        "past_horizon": None if math.isinf(past) else past,
        "past_horizon_unbounded": math.isinf(past),
    }


def _check_spec(argument: str, reporter: Reporter) -> dict[str, Any]:
    from ..reports.cases import Case
    from ..stl.traps import formula_warnings

    formula, text, source = load_spec(argument)
    reporter.warn(formula_warnings(formula, text=text, source=source))
    reporter.add(source or "spec", [Case("spec", CLASSNAME, message=format_formula(formula),
                                         file=source, line=1 if source else None)])
    return _describe(formula)


def _check_mission(argument: str, reporter: Reporter) -> dict[str, Any]:
    from ..mission.loader import load_mission
    from ..mission.positions import mission_locations
    from ..mission.traps import mission_warnings
    from ..reports.outcomes import SPEC_CASE, Outcome, outcome_cases
    from ..stl.parser import parse_formula

    mission = load_mission(argument)
    reporter.warn(mission_warnings(mission))
    where = mission_locations(mission.text, argument)
    names: list[str | None] = [*mission.formulas, None]
    cases = outcome_cases([Outcome(n, None, True) for n in names], CLASSNAME, where)
    cases = [dataclasses.replace(c, message="valid") for c in cases]
    reporter.add(argument, cases, mission=mission.name)
    spec_as_written = parse_formula(mission.spec_text, resolve=False, regions=mission.regions,
                                    groups=mission.groups, agents=mission.agents)
    return {
        "file": argument,
        "kind": "mission",
        "name": mission.name,
        "model": mission.model.id,
        **({"agents": {k: a.model.id for k, a in mission.agents.items()}}
           if mission.agents else {}),
        "formulas": {k: format_formula(v) for k, v in mission.formulas.items()},
        SPEC_CASE: format_formula(spec_as_written),
        **{k: v for k, v in _describe(mission.spec).items() if k != "formula"},
    }


def _report_error(reporter: Reporter, argument: str, err: SpecError) -> None:
    from ..reports.outcomes import SPEC_CASE, error_case

    if not reporter.wanted:
        return
    name = "spec"
    if is_mission_argument(argument):
        from ..io import read_text_file
        from ..mission.positions import mission_locations

        try:
            text = read_text_file(argument, "mission file", encoding="utf-8-sig")
        except SpecError:
            text = ""
        found, owner = mission_locations(text, argument).owner(err.line, err.column)
        name = (SPEC_CASE if owner is None else owner) if found else argument
    reporter.add(argument if argument != name else name, [
        error_case(err, name, CLASSNAME, file=argument if is_mission_argument(argument) else None)
    ])


def _print_text(doc: dict[str, Any], several: bool) -> None:
    if doc.get("kind") == "mission":
        print(f"{printable(doc['file'], lines=False)}: mission "
              f"'{printable(doc['name'], lines=False)}' is valid (model {doc['model']})")
        if doc.get("agents"):
            models = list(dict.fromkeys(doc["agents"].values()))
            counts = ", ".join(f"{list(doc['agents'].values()).count(m)} x {m}" for m in models)
            names = ", ".join(printable(name, lines=False) for name in doc["agents"])
            print(f"  agents: {names} ({counts})")
        for name, text in doc["formulas"].items():
            print(f"  {name}: {text}")
        print(f"  spec: {doc['spec']}")
        indent = "  "
    else:
        print(doc["formula"])
        indent = ""
    names = doc["signals"]
    print(f"{indent}signals: {', '.join(names) if names else '(none)'}")
    future = math.inf if doc["future_horizon_unbounded"] else doc["future_horizon"]
    past = math.inf if doc["past_horizon_unbounded"] else doc["past_horizon"]
    print(f"{indent}horizon: {_seconds(future)} into the future, {_seconds(past)} into the past")


def _seconds(value: float) -> str:
    return "unbounded" if math.isinf(value) else f"{format_number(value)} s"
