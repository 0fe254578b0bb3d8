"""Composed YAML as input: measured before it is read (aliases, nesting, cycles), merges as
safe_load has them, large files composed fast."""

from __future__ import annotations

import time

import pytest
import yaml

from stlcg_cli.errors import SpecError
from stlcg_cli.limits import YAML_DEPTH
from stlcg_cli.mission.loader import parse_mission

MISSION = """\
name: m
dynamics: {model: single-integrator}
time: {horizon: 1.0, dt: 0.5}
signals: {d: "norm(px - 1, py)"}
spec: "F (d <= 0.5)"
design:
  kind: open-loop
  input_bounds: {vx: [-2, 2], vy: [-2, 2]}
"""


def _error(extra: str) -> SpecError:
    with pytest.raises(SpecError) as info:
        parse_mission(MISSION + extra, "m.yaml")
    return info.value


def test_an_alias_bomb_is_refused_before_it_is_expanded():
    levels = ["g0: &a0 [" + ", ".join(["x"] * 10) + "]"]
    levels += [f"g{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]" for i in range(1, 10)]
    start = time.perf_counter()
    err = _error("groups:\n" + "".join(f"  {line}\n" for line in levels))
    assert time.perf_counter() - start < 5
    assert "YAML_NODES" in err.message and (err.line, err.column) == (15, 7)


@pytest.mark.parametrize("extra, line", [
    ("groups:\n  g: &a [r, *a]\n", 10),
    ("regions: &a {r: *a}\n", 9),
    ("groups:\n  g: &a [[r, [*a]]]\n", 10),
])
def test_a_recursive_alias_is_refused_where_it_is_anchored(extra, line):
    err = _error(extra)
    assert "recursive alias" in err.message and err.line == line


@pytest.mark.parametrize("value", [
    "[" * 10_000 + "]" * 10_000,           # past libyaml's own limit
    "[" * (YAML_DEPTH + 5) + "r" + "]" * (YAML_DEPTH + 5),
    "\n    " + "- " * 5_000 + "x",        # block style
    "\n    " + "- " * (YAML_DEPTH + 5) + "x",
])
def test_deep_nesting_is_bad_input_not_a_recursion_error(value):
    err = _error(f"groups:\n  g: {value}\n")
    assert "nest" in err.message and err.line is not None


def test_pyyaml_s_own_composer_s_recursion_is_bad_input_too(monkeypatch):
    import stlcg_cli.mission.yamlnodes as nodes

    monkeypatch.setattr(nodes, "_LOADER", yaml.SafeLoader)
    err = _error("groups:\n  g:\n    " + "- " * 5_000 + "x\n")
    assert "YAML_DEPTH" in err.message or "nest" in err.message


def test_a_key_beside_a_merge_overrides_the_merged_one_as_in_safe_load():
    extra = ("regions:\n"
             "  base: &g {ball: {center: {px: 1, py: 0}, radius: 0.5}}\n"
             "  near: {<<: *g, ball: {center: {px: 2, py: 0}, radius: 0.2}}\n"
             "  both: {<<: [*g, {ball: {center: {px: 3, py: 0}, radius: 0.1}}]}\n")
    mission = parse_mission(MISSION + extra, "m.yaml")
    loaded = yaml.safe_load(MISSION + extra)["regions"]
    for name in ("base", "near", "both"):
        ball = loaded[name]["ball"]
        assert mission.regions[name].radius == ball["radius"]
        assert dict(mission.regions[name].center)["px"] == ball["center"]["px"]


def test_a_merge_inside_a_merged_mapping_keeps_safe_load_semantics():
    extra = ("regions:\n"
             "  a: &a {ball: {center: {px: 1, py: 0}, radius: 0.5}}\n"
             "  b: &b {<<: *a, ball: {center: {px: 2, py: 0}, radius: 0.4}}\n"
             "  c: {<<: *b}\n")
    mission = parse_mission(MISSION + extra, "m.yaml")
    assert [mission.regions[n].radius for n in "abc"] == [0.5, 0.4, 0.4]


def test_a_key_written_twice_is_still_an_error():
    err = _error("regions:\n  a: {ball: {center: {px: 1}, radius: 1}, ball: 2}\n")
    assert "duplicate key 'ball'" in err.message


def test_many_keys_reach_their_error_in_seconds():
    params = ", ".join(f"k{i}: 1" for i in range(150_000))
    text = MISSION.replace("{model: single-integrator}",
                           "\n  model: single-integrator\n  params: {" + params + "}")
    start = time.perf_counter()
    with pytest.raises(SpecError, match="has no parameters"):
        parse_mission(text, "m.yaml")
    assert time.perf_counter() - start < 10  # PyYAML's pure-Python composer: about 25 s


def test_an_early_syntax_error_keeps_pyyaml_s_description():
    with pytest.raises(SpecError, match=r"expected ',' or '}', but got"):
        parse_mission(MISSION.replace("dt: 0.5}", "dt: 0.5"), "m.yaml")
