"""Mission files: hard constraints, actuator limits and quadratic costs, with located errors."""

from __future__ import annotations

import math

import pytest

from stlcg_cli.errors import SpecError
from stlcg_cli.mission.loader import parse_mission

BASE = """\
name: base
dynamics: {model: double-integrator-2d}
time: {horizon: 2.0, dt: 0.25}
signals: {v: "norm(vx, vy)"}
spec: "F (px >= 1)"
design:
  kind: tracking
  bounds: [-5, 5]
exogenous:
  initial_state: {px: [-0.1, 0.1]}
"""


def load(extra: str):
    return parse_mission(BASE + extra, "m.yaml")


def error_of(extra: str) -> SpecError:
    with pytest.raises(SpecError) as info:
        load(extra)
    return info.value


def line_of(extra: str, needle: str) -> int:
    """1-based line of the first occurrence of needle in BASE + extra."""
    return next(i for i, line in enumerate((BASE + extra).splitlines(), 1) if needle in line)


def test_constraints_are_read_with_windows_in_steps():
    m = load(
        "constraints:\n"
        "  arena: {expr: px, bounds: [-1, 11]}\n"
        "  speed: {expr: 'v', bounds: [null, 2.0]}\n"
        "  late: {expr: 'py + t', bounds: [0, 10], window: [0.5, 1.5]}\n"
        "  tail: {expr: px, bounds: [0, null], window: [1.0, inf]}\n"
    )
    arena, speed, late, tail = (m.constraints[k] for k in ("arena", "speed", "late", "tail"))
    assert (arena.lo, arena.hi, arena.first, arena.last, arena.window) == (-1, 11, 0, 8, None)
    assert (speed.lo, speed.hi) == (None, 2.0)
    assert (late.first, late.last, late.window) == (2, 6, (0.5, 1.5))
    assert (tail.first, tail.last, tail.hi) == (4, 8, None) and math.isinf(tail.window[1])
    assert arena.line == line_of("constraints:\n  arena", "arena")


def test_unknown_name_in_a_constraint_is_located_with_a_suggestion():
    extra = "constraints:\n  arena: {expr: 'pxx + 1', bounds: [-1, 1]}\n"
    err = error_of(extra)
    assert "unknown name 'pxx'" in err.message and "did you mean 'px'" in err.message
    assert err.line == line_of(extra, "pxx")
    assert err.column == (BASE + extra).splitlines()[err.line - 1].index("pxx") + 1


def test_a_syntax_error_in_a_constraint_expression_is_located():
    extra = "constraints:\n  c: {expr: 'px +* 2', bounds: [0, 1]}\n"
    err = error_of(extra)
    assert err.line == line_of(extra, "+*")


@pytest.mark.parametrize(
    ("extra", "needle", "message"),
    [
        ("constraints:\n  c: {expr: px, bounds: [2, 1]}\n", "[2, 1]", "lo > hi"),
        ("constraints:\n  c: {expr: px, bounds: [null, null]}\n", "[null", "both sides"),
        ("constraints:\n  c: {expr: px, bounds: [0, 1], window: [0.3, 1]}\n", "0.3",
         "not a multiple of dt"),
        ("constraints:\n  c: {expr: px, bounds: [0, 1], window: [1, 0.5]}\n", "[1, 0.5]",
         "is empty"),
        ("constraints:\n  c: {expr: px, bounds: [0, 1], window: [3, 4]}\n", "[3, 4]",
         "after the horizon"),
        ("constraints:\n  c: {expr: px, bound: [0, 1]}\n", "bound:", "did you mean 'bounds'"),
        ("constraints:\n  c: {input: ux, bounds: [0, 1]}\n", "input:", "actuator_limits"),
    ],
)
def test_bad_constraints_are_located(extra, needle, message):
    err = error_of(extra)
    assert message in err.message
    assert err.line == line_of(extra, needle)


def test_actuator_limits_of_a_tracking_design():
    m = parse_mission(BASE.replace("bounds: [-5, 5]",
                                   "bounds: [-5, 5]\n  actuator_limits: {ux: [-1, 1], "
                                   "uy: [null, 0.5]}"), "m.yaml")
    assert m.design.actuator_limits == {"ux": (-1.0, 1.0), "uy": (-math.inf, 0.5)}


def test_actuator_limits_errors():
    text = BASE.replace("bounds: [-5, 5]", "bounds: [-5, 5]\n  actuator_limits: {uxx: [-1, 1]}")
    with pytest.raises(SpecError, match="did you mean 'ux'") as info:
        parse_mission(text, "m.yaml")
    assert info.value.line == 9
    text = BASE.replace("bounds: [-5, 5]", "bounds: [-5, 5]\n  actuator_limits: {ux: [1, -1]}")
    with pytest.raises(SpecError, match="lo > hi"):
        parse_mission(text, "m.yaml")
    open_loop = BASE.replace(
        "kind: tracking\n  bounds: [-5, 5]",
        "kind: open-loop\n  input_bounds: {ux: [-1, 1], uy: [-1, 1]}\n"
        "  actuator_limits: {ux: [-1, 1]}",
    )
    with pytest.raises(SpecError, match="already boxed by 'input_bounds'"):
        parse_mission(open_loop, "m.yaml")


def test_quadratic_costs_are_read():
    m = load("cost:\n  effort_weight: 0.5\n  state_weights: {px: 0.1, py: 0.2}\n"
             "  state_targets: {px: 1.0}\n  input_weights: {ux: 0.01}\n"
             "  terminal_weights: {vx: 3}\n")
    c = m.cost
    assert c.effort_weight == 0.5 and c.quadratic
    assert c.state_weights == {"px": 0.1, "py": 0.2} and c.state_targets == {"px": 1.0}
    assert c.input_weights == {"ux": 0.01} and c.terminal_weights == {"vx": 3.0}
    assert not load("cost: {effort_weight: 1}\n").cost.quadratic


@pytest.mark.parametrize(
    ("extra", "needle", "message"),
    [
        ("cost:\n  state_weights: {pxx: 1}\n", "pxx", "did you mean 'px'"),
        ("cost:\n  input_weights: {ux: -1}\n", "-1", "must be >= 0"),
        ("cost:\n  input_weights: {px: 1}\n", "px: 1", "unknown input 'px'"),
        ("cost:\n  state_weights: {px: 1}\n  state_targets: {py: 1}\n", "py: 1",
         "has no weight"),
        ("cost:\n  state_weight: {px: 1}\n", "state_weight:", "did you mean 'state_weights'"),
    ],
)
def test_bad_costs_are_located(extra, needle, message):
    err = error_of(extra)
    assert message in err.message
    assert err.line == line_of(extra, needle)
