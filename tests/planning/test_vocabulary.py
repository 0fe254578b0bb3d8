"""The planner's settings vocabulary is defined once (``PlannerSettings``): the mission file's
``planner:`` keys, the JSON Schema, `stlplan plan`'s options and the docs agree with it."""

from __future__ import annotations

import dataclasses
import inspect
import json
from pathlib import Path

import click
import typer

from stlcg_cli.cli import plan_cmd
from stlcg_cli.mission._reading import PLANNER_KEYS
from stlcg_cli.planning import PlannerSettings

ROOT = Path(__file__).resolve().parents[2]
FIELDS = {f.name for f in dataclasses.fields(PlannerSettings)}
#: Settings a mission file does not set, and why: the adversary's budget and restarts are
#: the judge's (every method is judged by the same falsifier), the optimiser's learning
#: rate and temperature and the exact penalty's weight are internal constants.
NOT_IN_MISSIONS = {"adversary_budget", "adversary_restarts", "learning_rate", "temperature",
                   "constraint_weight"}
#: Mission keys that are no planner setting: the run's seed (``plan``'s argument).
NOT_SETTINGS = {"seed"}


def test_every_mission_key_is_a_setting_and_every_setting_a_key_or_exempt():
    assert set(PLANNER_KEYS) - NOT_SETTINGS <= FIELDS
    assert FIELDS - set(PLANNER_KEYS) == NOT_IN_MISSIONS


def test_the_schema_lists_the_mission_keys():
    schema = json.loads((ROOT / "stlcg_cli" / "schemas" / "mission.schema.json").read_text())
    assert set(schema["properties"]["planner"]["properties"]) == set(PLANNER_KEYS)


def test_plans_options_are_settings_and_exist():
    params = {opt for p in _plan_params() for opt in p.opts + p.secondary_opts}
    for field, option in plan_cmd.OPTIONS.items():
        assert field in FIELDS, field
        assert option in params, option


def test_plan_passes_every_option_it_names_and_only_those():
    source = inspect.getsource(plan_cmd.plan)
    overrides = source[source.index("PlanRequest(overrides={"):source.index("}, seed=")]
    named = {k for k in plan_cmd.OPTIONS if f'"{k}":' in overrides}
    assert named == set(plan_cmd.OPTIONS)


def _plan_params() -> list[click.Parameter]:
    app = typer.Typer()
    app.command()(plan_cmd.plan)
    return typer.main.get_command(app).params
