"""The example missions in specs/: each loads, means what its comments say, and validates
against the JSON schema editors use (which must stay in step with the loader)."""

from __future__ import annotations

import json
import math
from importlib import resources
from pathlib import Path

import jsonschema
import pytest
import yaml

from stlcg_cli.dynamics.registry import BUILTINS
from stlcg_cli.mission import loader
from stlcg_cli.mission.loader import load_mission, parse_mission
from stlcg_cli.mission.model import Box
from stlcg_cli.stl.parser import parse_expression, parse_formula

SPECS = Path(__file__).resolve().parents[2] / "specs"
MISSIONS = sorted(SPECS.glob("*.yaml"))

# file -> (model, steps, knots, chi components)
EXPECTED = {
    "satellite-mission-1.yaml": ("cw-satellite", 100, 100, 6),
    "satellite-mission-2.yaml": ("cw-satellite", 100, 100, 6),
    "satellite-mission-1-leo.yaml": ("cw-satellite", 100, 100, 6),
    "turtlebot-loiter.yaml": ("dubins", 300, 300, 3),
    "reach-avoid-2d.yaml": ("double-integrator-2d", 50, 11, 4),
    "regions-demo.yaml": ("single-integrator", 16, 16, 2),
    "fleet-wall-swap.yaml": ("fleet", 32, 17, 8),
    "fleet-cover.yaml": ("fleet", 24, 13, 6),
    "fleet-formation.yaml": ("fleet", 24, 13, 6),
}


@pytest.fixture(scope="module")
def schema() -> dict:
    text = resources.files("stlcg_cli").joinpath("schemas/mission.schema.json").read_text()
    data = json.loads(text)
    jsonschema.Draft202012Validator.check_schema(data)
    return data


@pytest.fixture(scope="module")
def missions():
    return {path.name: load_mission(path) for path in MISSIONS}


def test_every_example_is_listed():
    assert sorted(p.name for p in MISSIONS) == sorted(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_example_loads_with_expected_shape(missions, name):
    model, steps, knots, chi = EXPECTED[name]
    m = missions[name]
    assert m.model.id == model and m.steps == steps
    assert m.source == str(SPECS / name) and m.name == name.removesuffix(".yaml")
    ex = m.exogenous
    assert len(ex.initial_state) + len(ex.params) + len(ex.disturbance) == chi
    shapes = {k: v.shape for k, v in m.design.init.items()}
    n, u = len(m.model.states), len(m.model.inputs)
    if m.design.kind == "tracking":
        assert shapes == {"K": (u, n), "u_ref": (knots, u), "x_ref": (knots, n)}
    else:
        assert shapes == {"u": (knots, u)}


@pytest.mark.parametrize("path", MISSIONS, ids=lambda p: p.name)
def test_example_validates_against_the_schema(schema, path):
    jsonschema.validate(yaml.safe_load(path.read_text(encoding="utf-8")), schema)


def test_satellite_missions_are_the_papers(missions):
    psi_1 = parse_formula("F (r <= 0.1) and ((r >= 2) U G (v <= 0.1))")
    loiter = parse_formula("F (G[0, 10] (2 <= r and r <= 3))")
    m1, m2 = missions["satellite-mission-1.yaml"], missions["satellite-mission-2.yaml"]
    leo = missions["satellite-mission-1-leo.yaml"]
    assert m1.spec == psi_1 and leo.spec == psi_1
    reach, speed_limit = psi_1.operands
    assert m2.spec == parse_formula(
        "reach and speed_limit and loiter",
        {"reach": reach, "speed_limit": speed_limit, "loiter": loiter},
    )
    assert set(m2.formulas) == {"reach", "speed_limit", "loiter"}
    for m in (m1, m2, leo):
        assert (m.horizon, m.dt, m.params["mass"]) == (200.0, 2.0, 500.0)
        assert m.design.kind == "tracking" and m.design.bounds == (-100, 100)
        assert m.design.init["K"].tolist() == [
            [50, 0, 0, 50, 0, 0], [0, 50, 0, 0, 50, 0], [0, 0, 50, 0, 0, 50]
        ]
        assert not m.design.init["u_ref"].any() and not m.design.init["x_ref"].any()
        ex = m.exogenous.initial_state
        assert ex["px"] == ex["py"] == Box(10, 13, 11.5)
        assert ex["pz"] == Box(-3, 3, 0)
        assert ex["vx"] == ex["vy"] == ex["vz"] == Box(-1, 1, 0)
        assert m.cost.effort_weight == 5e-5
        assert m.planner == {
            "method": "cg", "initial_examples": 8, "max_rounds": 10, "smoothing": 1000,
            "tolerance": 0.1, "inner_iterations": 500, "adversary_iterations": 100,
            "objective": "mean",
        }

    def mean_motion(m):
        return math.sqrt(m.params["mu"] / m.params["semi_major_axis"] ** 3)

    assert mean_motion(m1) == pytest.approx(0.0952, abs=1e-4)  # the reference's 66 s orbit
    assert 2 * math.pi / mean_motion(m1) == pytest.approx(66, abs=0.5)
    assert mean_motion(leo) == pytest.approx(1.143e-3, rel=1e-3)  # a real 353 km orbit


def test_turtlebot_is_the_demonstration(missions):
    m = missions["turtlebot-loiter.yaml"]
    assert (m.horizon, m.dt) == (30.0, 0.1)
    assert m.design.kind == "open-loop"
    assert m.design.input_bounds == {"v": (0.1, 0.5), "omega": (-1.0, 1.0)}
    assert m.design.init["u"][0].tolist() == [0.3, 0.0]
    ex = m.exogenous.initial_state
    assert (ex["x"].lo, ex["x"].hi, ex["y"].lo, ex["y"].hi) == (-1.25, -1.15, -1.55, -1.45)
    assert ex["heading"].lo == pytest.approx(math.pi / 2 - 0.01, abs=1e-6)
    assert ex["heading"].hi == pytest.approx(math.pi / 2 + 0.01, abs=1e-6)
    # the reference's F(G(||p|| <= 0.2)) and F(G[0,10](0.5 <= ||p|| and ||p|| <= 1.0))
    assert m.signals == {"r": parse_expression("norm(x, y)")}
    assert m.spec == parse_formula("F (G (r <= 0.2)) and F (G[0, 10] (0.5 <= r and r <= 1.0))")
    assert m.cost.effort_weight == 0.0


def test_reach_avoid_has_wind(missions):
    m = missions["reach-avoid-2d.yaml"]
    assert m.params == {"mass": 1.0}
    assert m.exogenous.disturbance == {"wx": Box(-0.05, 0.05, 0.0), "wy": Box(-0.05, 0.05, 0.0)}
    assert (m.design.knot_every, m.design.interpolation) == (5, "linear")
    assert set(m.formulas) == {"reach", "avoid", "stay_in_bounds"}


def test_regions_demo_reaches_the_goal_box_avoiding_every_obstacle(missions):
    m = missions["regions-demo.yaml"]
    assert set(m.regions) == {"goal", "post", "block", "arena"}
    assert m.groups == {"obstacles": ("post", "block")}
    tables = {"regions": m.regions, "groups": m.groups}
    assert m.formulas["avoid"] == parse_formula("G outside(post) and G outside(block)", **tables)
    reach, avoid = m.formulas["reach"], m.formulas["avoid"]
    assert m.spec == parse_formula("reach and avoid and G inside(arena)",
                                   {"reach": reach, "avoid": avoid}, **tables)


# ----------------------------------------------------------------------------- the schema


def test_schema_lists_what_the_loader_accepts(schema):
    props = schema["properties"]
    assert tuple(props) == loader.TOP_LEVEL
    one_agent, fleet = schema["oneOf"]
    assert schema["required"] + one_agent["required"] == [
        k for k in loader.REQUIRED if k in schema["required"]] + [
        k for k in loader.REQUIRED if k not in schema["required"]]
    assert set(schema["required"] + fleet["required"]) == set(loader.FLEET_REQUIRED)
    assert [n["required"][0] for n in fleet["not"]["anyOf"]] == list(loader.PER_AGENT)
    assert tuple(schema["$defs"]["agent"]["properties"]) == loader.AGENT_KEYS
    assert schema["$defs"]["agent"]["required"] == list(loader.AGENT_REQUIRED)
    assert tuple(props["planner"]["properties"]) == tuple(loader.PLANNER_KEYS)
    assert props["planner"]["properties"]["method"]["enum"] == list(loader.PLANNER_METHODS)
    assert props["planner"]["properties"]["objective"]["enum"] == list(loader.PLANNER_OBJECTIVES)
    assert props["design"]["properties"]["kind"]["enum"] == list(loader.DESIGN_KINDS)
    assert props["dynamics"]["properties"]["model"]["anyOf"][0]["enum"] == list(BUILTINS)


MINIMAL = {
    "name": "m",
    "dynamics": {"model": "dubins"},
    "time": {"horizon": 1.0, "dt": 0.5},
    "spec": "F (x > 0)",
    "design": {"kind": "open-loop", "input_bounds": {"v": [0, 1], "omega": [-1, 1]}},
}


def _with(path: str, value) -> dict:
    doc = json.loads(json.dumps(MINIMAL))
    *parents, last = path.split(".")
    node = doc
    for key in parents:
        node = node[key]
    if value is None:
        del node[last]
    else:
        node[last] = value
    return doc


def test_minimal_mission_is_valid_for_both(schema):
    jsonschema.validate(MINIMAL, schema)
    parse_mission(yaml.safe_dump(MINIMAL))


@pytest.mark.parametrize(
    ("path", "value"),
    [
        ("spec", None),
        ("tiem", {"horizon": 1.0, "dt": 0.5}),
        ("time.dt", 0),
        ("time.dt", "fast"),
        ("design.kind", "closed-loop"),
        ("design.input_bounds", None),
        ("design.bounds", [-1, 1]),
        ("design.knot_every", 0),
        ("design.input_bounds.v", [0, 1, 2]),
        ("exogenous", {"initial_state": {"x": [0]}}),
        ("exogenous", {"disturbance": {"wx": -1}}),
        ("exogenous", {"initial_state": {"x": {"lo": 0}}}),
        ("cost", {"effort_weight": -1}),
        ("planner", {"method": "sgd"}),
        ("planner", {"seed": -1}),
        ("planner", {"max_round": 3}),
        ("regions", {"r": {"ball": {"center": {"x": 0}, "radius": -1}}}),
        ("regions", {"r": {"ball": {"center": {"x": 0}, "radius": 0}}}),
        ("regions", {"r": {"box": {"x": [0, 1]}, "ball": {"center": {"x": 0}, "radius": 1}}}),
        ("regions", {"r": {"polygon": {"over": ["x", "y"], "vertices": [[0, 0], [1, 0]]}}}),
        ("regions", {"r": {"halfspace": {"normal": {"x": 1}}}}),
        ("regions", {"r": {"disc": {"center": {"x": 0}, "radius": 1}}}),
        ("groups", {"g": "r"}),
    ],
)
def test_schema_and_loader_both_reject(schema, path, value):
    doc = _with(path, value)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(doc, schema)
    with pytest.raises(loader.SpecError):
        parse_mission(yaml.safe_dump(doc))


def test_schema_accepts_box_forms(schema):
    doc = _with("exogenous", {"initial_state": {"x": {"lo": 0, "hi": 1, "nominal": 0.2},
                                                "y": [0, 1]},
                              "disturbance": {"wx": 0.1, "wy": [-0.1, 0.2]}})
    jsonschema.validate(doc, schema)
    parse_mission(yaml.safe_dump(doc))
