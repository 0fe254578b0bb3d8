"""The family generators: valid, deterministic missions that reproduce stlpy's layouts."""

from __future__ import annotations

from pathlib import Path

import pytest

from stlcg_cli.bench.families import (
    FAMILIES,
    family_summary,
    generate,
    instance_name,
    label,
    write_instances,
)
from stlcg_cli.errors import SpecError
from stlcg_cli.mission.loader import load_mission
from stlcg_cli.mission.loader import parse_mission as load_mission_text

SUITE = Path(__file__).resolve().parents[2] / "specs" / "benchmarks"


def boxes(mission) -> dict[str, tuple[tuple[str, float, float], ...]]:
    return {name: region.bounds for name, region in mission.regions.items()}


ONE_AGENT = [name for name in FAMILIES if not name.startswith("fleet")]
HARD = {"arena_x", "arena_y", "speed_x", "speed_y"}


@pytest.mark.parametrize("name", list(FAMILIES))
@pytest.mark.parametrize("seed", [None, 0, 7])
def test_every_family_generates_a_valid_deterministic_mission(name, seed):
    text = generate(name, seed)
    assert text == generate(name, seed)
    mission = load_mission_text(text)
    assert mission.name == instance_name(name, seed)
    assert mission.steps == FAMILIES[name].horizon
    assert mission.design.kind == "open-loop"
    agents = list(mission.agents) or [None]
    prefix = [f"{a}." if a else "" for a in agents]
    assert set(mission.constraints) == {p + c for p in prefix for c in HARD}
    assert set(mission.exogenous.initial_state) == {p + q for p in prefix for q in ("px", "py")}


@pytest.mark.parametrize("size", [1, 2, 8, 32])
def test_a_fleet_instance_has_its_size_spaced_starts_and_goals(size):
    import itertools
    import math

    mission = load_mission_text(generate("fleet-goals", 104, size=size))
    assert list(mission.agents) == [f"r{i}" for i in range(1, size + 1)]
    box = mission.exogenous.initial_state
    starts = [(box[f"{a}.px"].nominal, box[f"{a}.py"].nominal) for a in mission.agents]
    goals = [mission.regions[f"g{i}"] for i in range(1, size + 1)]
    assert len(goals) == size
    for (x1, y1), (x2, y2) in itertools.combinations(starts, 2):
        assert math.hypot(x1 - x2, y1 - y2) >= 1.0 - 1e-9
    assert all(1 <= x <= 9 and 1 <= y <= 9 for x, y in starts)
    apart = mission.formulas["apart"]  # one G (dist >= 0.5) per unordered pair
    pairs = len(apart.operands) if size > 2 else int(size == 2)
    assert pairs == size * (size - 1) // 2
    assert size > 1 or apart.value is True


def test_horizon_and_size_shape_the_instance():
    mission = load_mission_text(generate("door-puzzle", 3, horizon=40, size=4))
    assert mission.steps == 40
    assert {f"door{i}" for i in range(1, 5)} <= set(mission.regions)
    mission = load_mission_text(generate("stepping-stones", 3, size=9))
    assert len([r for r in mission.regions if r.startswith("s")]) == 9
    either = load_mission_text(generate("either-or", None, horizon=100))
    assert "F[0, 95]" in either.formula_texts["visit"]


def test_seeds_draw_other_instances():
    assert generate("narrow-passage", 1) != generate("narrow-passage", 2)
    assert generate("multi-target", 1) != generate("multi-target", 2)


@pytest.mark.parametrize(("name", "suite"), [("multi-target", "multi-target.yaml"),
                                             ("stepping-stones", "stepping-stones.yaml"),
                                             ("narrow-passage", "narrow-passage.yaml"),
                                             ("either-or", "either-or.yaml"),
                                             ("door-puzzle", "door-puzzle.yaml")])
def test_stlpys_own_example_has_the_suites_layout(name, suite):
    generated = load_mission_text(generate(name, None))
    transcribed = load_mission(SUITE / suite)
    got, want = boxes(generated), boxes(transcribed)
    assert set(got) == set(want)
    for region, bounds in want.items():
        for (axis, lo, hi), (axis2, lo2, hi2) in zip(bounds, got[region]):
            assert axis == axis2
            assert lo2 == pytest.approx(lo, abs=1e-4) and hi2 == pytest.approx(hi, abs=1e-4)
    assert generated.spec == transcribed.spec


def test_stlpy_starts_are_kept():
    narrow = load_mission_text(generate("narrow-passage", None))
    assert narrow.exogenous.initial_state["px"].nominal == pytest.approx(3.0)
    assert narrow.exogenous.initial_state["py"].nominal == pytest.approx(3.6)
    stones = load_mission_text(generate("stepping-stones", None))
    box = stones.exogenous.initial_state["px"]
    assert box.hi - box.lo == pytest.approx(0.02)


@pytest.mark.parametrize(("args", "message"), [
    (("narrow-pasage", 0), "did you mean 'narrow-passage'"),
    (("narrow-passage", -1), "seed"),
    (("narrow-passage", 0, 2), "horizon"),
    (("narrow-passage", 0, 25, 3), "has no size"),
    (("door-puzzle", 0, 25, 5), "key/door pairs"),
    (("fleet-goals", 0, 20, 33), "agents"),
    (("fleet-goals", 0, 20, 0), "agents"),
])
def test_bad_parameters_are_refused(args, message):
    with pytest.raises(SpecError, match=message):
        generate(*args)


def test_write_instances_is_idempotent(tmp_path):
    paths = write_instances(tmp_path / "m", "either-or", [3, 4], horizon=30)
    assert [p.name for p in paths] == ["either-or-T30-s3.yaml", "either-or-T30-s4.yaml"]
    stamp = paths[0].stat().st_mtime_ns
    again = write_instances(tmp_path / "m", "either-or", [3], horizon=30)
    assert again == paths[:1] and paths[0].stat().st_mtime_ns == stamp
    assert load_mission(paths[1]).steps == 30


def test_labels_and_the_family_table():
    rows = [
        {"mission": "a-s0", "success": True, "certified": "certified", "status": "robust",
         "wall_s": 10.0},
        {"mission": "a-s1", "success": False, "certified": None, "status": "infeasible",
         "wall_s": 4.0},
        {"mission": "a-s2", "success": True, "certified": "inconclusive",
         "status": "robust", "wall_s": 30.0},
    ]
    assert [label([r]) for r in rows] == ["feasible", "infeasible", "unknown"]
    table = family_summary(rows, {"a-s0": "a", "a-s1": "a", "a-s2": "a"})
    assert "| a | 3 | 1 | 1 | 1 | 10.0 | 30.0 | 4.0 |" in table
