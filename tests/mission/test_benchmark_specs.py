"""The planning benchmark suite (specs/benchmarks/): each scenario loads, validates against
the schema, says what its header says, and its start box lies where the comments put it."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import yaml

from stlcg_cli.mission.loader import load_mission
from stlcg_cli.stl.numpy_eval import evaluate

SUITE = Path(__file__).resolve().parents[2] / "specs" / "benchmarks"

# file -> (model, steps, regions, constraints, the start's centre)
EXPECTED = {
    "reach-avoid.yaml": ("double-integrator-2d", 10, 2, 0, (1.0, 2.0)),
    "either-or.yaml": ("double-integrator-2d", 20, 4, 4, (2.0, 2.0)),
    "multi-target.yaml": ("double-integrator-2d", 25, 11, 4, (5.0, 2.0)),
    "narrow-passage.yaml": ("double-integrator-2d", 25, 6, 4, (3.0, 3.6)),
    "door-puzzle.yaml": ("double-integrator-2d", 25, 10, 4, (6.0, 1.0)),
    "stepping-stones.yaml": ("double-integrator-2d", 15, 15, 4, (2.0, 1.3)),
    "unicycle-reach-avoid.yaml": ("dubins", 15, 2, 2, (1.0, 2.0)),
    "patrol.yaml": ("double-integrator-2d", 26, 3, 4, (2.0, 5.0)),
}


def test_the_suite_is_complete():
    assert sorted(p.name for p in SUITE.glob("*.yaml")) == sorted(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_scenario_loads_and_validates(name):
    path = SUITE / name
    schema = json.loads(
        resources.files("stlcg_cli").joinpath("schemas/mission.schema.json").read_text())
    jsonschema.validate(yaml.safe_load(path.read_text()), schema)
    model, steps, regions, constraints, centre = EXPECTED[name]
    m = load_mission(path)
    assert m.model.id == model and m.steps == steps
    assert m.dt == (0.1 if model == "dubins" else 1.0)
    assert len(m.regions) == regions and len(m.constraints) == constraints
    boxes = list(m.exogenous.initial_state.values())
    assert [b.nominal for b in boxes[:2]] == pytest.approx(list(centre))
    assert all(b.hi - b.lo <= 0.2 + 1e-12 for b in boxes)  # small start boxes, as stated


def test_stepping_stones_start_inside_the_stated_stone():
    """The header says (2, 1.3) lies 0.32 m inside stone s3: check it with the evaluator."""
    m = load_mission(SUITE / "stepping-stones.yaml")
    from stlcg_cli.stl.parser import parse_formula

    phi = parse_formula("inside(s3)", regions=m.regions)
    value = evaluate(phi, {"px": np.array([2.0]), "py": np.array([1.3])}, dt=1.0).value
    assert value == pytest.approx(0.3208, abs=1e-4)
