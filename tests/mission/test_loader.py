"""Mission loading: every kind of mistake is a SpecError at the right line and column.

Positions are 1-based and were counted by hand from the YAML texts below; ``BASE`` is a small
valid mission whose line numbers the comments give.
"""

from __future__ import annotations

import numpy as np
import pytest

from stlcg_cli.errors import SpecError
from stlcg_cli.mission.loader import load_mission, parse_mission
from stlcg_cli.mission.model import Box, knot_count
from stlcg_cli.stl import ast as A  # noqa: N812

BASE = """\
name: demo
dynamics:
  model: double-integrator-2d
  params: {mass: 2.0}
time: {horizon: 2.0, dt: 0.5}
signals:
  r: "norm(px, py)"
formulas:
  near: "F (r <= 1)"
spec: "near and G (abs(vx) <= 2)"
design:
  kind: tracking
  bounds: [-10, 10]
exogenous:
  initial_state: {px: [-1, 1], py: {lo: 0, hi: 2, nominal: 0.5}}
  disturbance: {wx: 0.1}
"""
# line  1 name            5 time        9 near         13 bounds
# line  2 dynamics        6 signals    10 spec         14 exogenous
# line  3 model           7 r          11 design       15 initial_state
# line  4 params          8 formulas   12 kind         16 disturbance


def variant(old: str, new: str, text: str = BASE) -> str:
    assert text.count(old) == 1, old
    return text.replace(old, new)


def error_of(text: str, source: str | None = "m.yaml") -> SpecError:
    with pytest.raises(SpecError) as info:
        parse_mission(text, source)
    return info.value


def assert_error(text: str, line: int, column: int, *fragments: str) -> SpecError:
    err = error_of(text)
    assert (err.line, err.column) == (line, column), str(err)
    for fragment in fragments:
        assert fragment in err.message, err.message
    assert err.source == "m.yaml" and err.text == text
    assert str(err).startswith(f"m.yaml:{line}:{column}: ")
    return err


# ----------------------------------------------------------------------------- a valid mission


def test_base_mission_loads_with_every_field_filled():
    m = parse_mission(BASE, "m.yaml")
    assert m.name == "demo" and m.model.id == "double-integrator-2d"
    assert m.params == {"mass": 2.0}
    assert (m.horizon, m.dt, m.steps) == (2.0, 0.5, 4)
    # every state, 0 unless fixed; exogenous ones have their nominal in their box
    assert m.initial_state == {"px": 0.0, "py": 0.0, "vx": 0.0, "vy": 0.0}
    assert m.signals == {"r": A.Call("norm", (A.Name("px"), A.Name("py")))}
    near = A.Eventually(A.Interval(), A.Predicate(A.Name("r"), "<=", A.Number(1.0)))
    assert m.formulas == {"near": near}
    speed = A.Always(
        A.Interval(), A.Predicate(A.Call("abs", (A.Name("vx"),)), "<=", A.Number(2.0))
    )
    assert m.spec == A.And((near, speed))
    assert m.exogenous.initial_state == {"px": Box(-1, 1, 0), "py": Box(0, 2, 0.5)}
    assert m.exogenous.disturbance == {"wx": Box(-0.1, 0.1, 0.0)}
    assert m.exogenous.params == {}
    d = m.design
    assert (d.kind, d.bounds, d.knot_every, d.interpolation) == ("tracking", (-10, 10), 1, "hold")
    assert {k: v.shape for k, v in d.init.items()} == {"K": (2, 4), "u_ref": (4, 2),
                                                       "x_ref": (4, 4)}
    assert all(v.dtype == np.float64 and not v.any() for v in d.init.values())
    assert m.cost.effort_weight == 0.0 and m.planner == {} and m.description == ""
    assert m.source == "m.yaml" and m.text == BASE
    assert m.signal_texts == {"r": "norm(px, py)"}
    assert m.formula_texts == {"near": "F (r <= 1)"}
    assert m.spec_text == "near and G (abs(vx) <= 2)"


def test_init_arrays_are_read_only():
    m = parse_mission(BASE)
    with pytest.raises(ValueError):
        m.design.init["K"][0, 0] = 1.0


def test_params_merge_over_model_defaults():
    m = parse_mission(variant("{mass: 2.0}", "{mean_motion: 0.1}",
                              BASE.replace("double-integrator-2d", "cw-satellite")
                              .replace("px, py", "px, py, pz").replace("vx", "vz")))
    assert m.params == {"mu": 3.986e14, "semi_major_axis": 6.731e6, "mean_motion": 0.1,
                        "mass": 500.0}


def test_a_parameter_may_be_set_and_exogenous():
    text = variant("  disturbance: {wx: 0.1}", "  params: {mass: {lo: 1, hi: 3, nominal: 2.5}}")
    m = parse_mission(text)
    assert m.params == {"mass": 2.0} and m.exogenous.params == {"mass": Box(1, 3, 2.5)}


def test_horizon_multiple_of_dt_within_floating_tolerance():
    m = parse_mission(variant("time: {horizon: 2.0, dt: 0.5}", "time: {horizon: 30, dt: 0.1}"))
    assert m.steps == 300 and m.design.init["u_ref"].shape == (300, 2)


def test_yaml_12_floats_are_numbers_where_numbers_are_expected():
    # PyYAML's YAML 1.1 rules read 2e0 and 5.0e-1 differently (a string, a float)
    m = parse_mission(variant("params: {mass: 2.0}", "params: {mass: 2e0}"))
    assert m.params["mass"] == 2.0
    assert_error(variant("params: {mass: 2.0}", 'params: {mass: "2.0"}'), 4, 18,
                 "dynamics.params.mass must be a number", "a string")


def test_optional_sections_may_be_empty_or_absent():
    text = variant('signals:\n  r: "norm(px, py)"\n', "signals:\n")
    text = variant('"F (r <= 1)"', '"F (norm(px, py) <= 1)"', text)
    text = variant("exogenous:\n  initial_state: {px: [-1, 1], py: {lo: 0, hi: 2, nominal: 0.5}}\n"
                   "  disturbance: {wx: 0.1}\n", "", text)
    m = parse_mission(text)
    assert m.signals == {} and m.exogenous.initial_state == {}
    assert m.initial_state == dict.fromkeys(("px", "py", "vx", "vy"), 0.0)


# ----------------------------------------------------------------------------- located errors

CASES = [
    # (old, new, line, column, fragments)
    # unknown keys, with did-you-mean
    ("time: {", "tiem: {", 5, 1, ["unknown key 'tiem'", "did you mean 'time'"]),
    ("  bounds: [-10, 10]\n", "  bounds: [-10, 10]\n  knots_every: 2\n", 14, 3,
     ["unknown key 'knots_every' in design", "did you mean 'knot_every'"]),
    ("time: {horizon: 2.0, dt: 0.5}", "time: {horizon: 2.0}\ndt: 0.5", 6, 1,
     ["dt: belongs under 'time', not at the top level"]),
    ("{horizon: 2.0, dt: 0.5}", "{horizon: 2.0, dt: 0.5, step: 1}", 5, 31,
     ["unknown key 'step' in time"]),
    # wrong types
    ("horizon: 2.0", "horizon: two", 5, 17, ["time.horizon must be a number", "'two'"]),
    ("dt: 0.5", "dt: yes", 5, 26, ["time.dt must be a number", "a boolean"]),
    ("name: demo", "name: [demo]", 1, 7, ["name must be a single value", "a list"]),
    ("name: demo", "name: 12", 1, 7, ["name must be a string", "an integer"]),
    ("signals:\n  r:", "signals:\n  - r:", 7, 3, ["signals must be a mapping", "a list"]),
    ('  r: "norm(px, py)"', "  r: 3", 7, 6, ["signals.r must be a string"]),
    ("  kind: tracking", "  kind: trackin", 12, 9,
     ["design.kind must be one of tracking, open-loop", "did you mean 'tracking'"]),
    ("bounds: [-10, 10]", "bounds: [-10, 10, 20]", 13, 11,
     ["design.bounds must be a list [lo, hi]"]),
    # missing required fields
    ('spec: "near and G (abs(vx) <= 2)"\n', "", 1, 1, ["missing the required key 'spec'"]),
    ("{horizon: 2.0, dt: 0.5}", "{horizon: 2.0}", 5, 7, ["time is missing the required key 'dt'"]),
    ("  kind: tracking\n", "", 12, 3, ["design is missing the required key 'kind'"]),
    ("  bounds: [-10, 10]\n", "", 12, 3, ["design is missing the required key 'bounds'"]),
    ("py: {lo: 0, hi: 2, nominal: 0.5}", "py: {lo: 0, nominal: 0.5}", 15, 36,
     ["missing the required key 'hi'"]),
    # time
    ("dt: 0.5", "dt: 0", 5, 26, ["time.dt must be a positive number"]),
    ("dt: 0.5", "dt: -0.5", 5, 26, ["time.dt must be a positive number"]),
    ("horizon: 2.0", "horizon: -2.0", 5, 17, ["time.horizon must be a positive number"]),
    ("horizon: 2.0", "horizon: 2.2", 5, 17, ["time.horizon 2.2 s must be a whole number",
                                             "4.4 steps"]),
    # boxes
    ("px: [-1, 1]", "px: [1, -1]", 15, 23, ["exogenous.initial_state.px", "lo > hi"]),
    ("{lo: 0, hi: 2, nominal: 0.5}", "{lo: 2, hi: 0}", 15, 36,
     ["exogenous.initial_state.py", "lo > hi"]),
    ("nominal: 0.5", "nominal: 5", 15, 60,
     ["exogenous.initial_state.py.nominal 5 is outside its box [0, 2]"]),
    ("px: [-1, 1]", "px: 1", 15, 23, ["exogenous.initial_state.px must be a box"]),
    ("{wx: 0.1}", "{wx: -0.1}", 16, 21, ["a number b means the box [-b, b]", ">= 0"]),
    ("bounds: [-10, 10]", "bounds: [10, -10]", 13, 11, ["design.bounds", "lo > hi"]),
    # names: model, params, states, disturbances
    ("model: double-integrator-2d", "model: double-integrator-2", 3, 10,
     ["unknown dynamics model 'double-integrator-2'", "did you mean 'double-integrator-2d'"]),
    ("{mass: 2.0}", "{mas: 2.0}", 4, 12,
     ["unknown parameter 'mas' in dynamics.params", "did you mean 'mass'"]),
    ("{px: [-1, 1],", "{pz: [-1, 1],", 15, 19,
     ["unknown state 'pz' in exogenous.initial_state", "states: px, py, vx, vy"]),
    ("{wx: 0.1}", "{wxx: 0.1}", 16, 17,
     ["unknown disturbance 'wxx'", "did you mean 'wx'", "has: wx, wy"]),
    ("exogenous:\n", "initial_state: {pxx: 1}\nexogenous:\n", 14, 17,
     ["unknown state 'pxx' in initial_state", "did you mean 'px'"]),
    ("exogenous:\n", "initial_state: {px: 1}\nexogenous:\n", 16, 19,
     ["state 'px' is both fixed by initial_state (line 14) and exogenous"]),
    ("  disturbance: {wx: 0.1}", "  params: {mas: [1, 3]}", 16, 12,
     ["unknown parameter 'mas' in exogenous.params", "did you mean 'mass'"]),
    # signals
    ('  r: "norm(px, py)"', '  r: "norm(px, pyy)"', 7, 16,
     ["unknown name 'pyy' in signal 'r'", "did you mean 'py'"]),
    ('  r: "norm(px, py)"', '  r: "norm(px, py)"\n  s: "2 * r"', 8, 11,
     ["signal 's' uses signal 'r'", "states, inputs and t only"]),
    ('  r: "norm(px, py)"', '  px: "norm(px, py)"', 7, 3, ["shadows the state 'px'"]),
    ('  r: "norm(px, py)"', '  vx: "norm(px, py)"', 7, 3, ["shadows the state 'vx'"]),
    ('  r: "norm(px, py)"', '  ux: "norm(px, py)"', 7, 3, ["shadows the input 'ux'"]),
    ('  r: "norm(px, py)"', '  t: "norm(px, py)"', 7, 3, ["t is the time signal"]),
    ('  r: "norm(px, py)"', '  F: "norm(px, py)"', 7, 3, ["'F' is a keyword"]),
    ('  r: "norm(px, py)"', '  r: "norm(px, py"', 7, 18, ["unexpected end of input"]),
    # formulas and spec: unknown signals and references
    ('"F (r <= 1)"', '"F (rr <= 1)"', 9, 13,
     ["unknown signal 'rr' in formula 'near'", "did you mean 'r'"]),
    ('spec: "near and G (abs(vx) <= 2)"', 'spec: "near and G (abs(vxx) <= 2)"', 10, 24,
     ["unknown signal 'vxx' in the spec", "did you mean 'vx'"]),
    ('spec: "near and', 'spec: "nearr and', 10, 7 + 1,
     ["unknown formula 'nearr' in the spec", "did you mean 'near'"]),
    ('spec: "near and', 'spec: "r and', 10, 8,
     ["signal 'r' is used as a formula", "'r > 0'"]),
    ('spec: "near and G (abs(vx) <= 2)"', 'spec: "G (near <= 2)"', 10, 11,
     ["'near' is a formula, not a signal"]),
    ('  near: "F (r <= 1)"', '  r: "F (px <= 1)"', 9, 3, ["formula name 'r' is already a signal"]),
    ('  near: "F (r <= 1)"', '  px: "F (px <= 1)"', 9, 3, ["shadows the state 'px'"]),
    # syntax errors inside spec strings
    ('spec: "near and G (abs(vx) <= 2)"', 'spec: "near and G (abs(vx) <= )"', 10, 31,
     ["unexpected ')'"]),
    ('"F (r <= 1)"', '"F[0, 0.7] (r <= 1)"', 9, 11, ["not a multiple of the sample time"]),
    ('"F (r <= 1)"', '"F[2, 1] (r <= 1)"', 9, 11, ["empty interval"]),
    # design: init arrays
    ("  bounds: [-10, 10]\n", "  bounds: [-10, 10]\n  init: {K: [[1, 2], [3, 4]]}\n", 14, 13,
     ["design.init.K must be 2 x 4", "got 2 x 2"]),
    ("  bounds: [-10, 10]\n", "  bounds: [-10, 10]\n  init: {K: [[1, 2, 3, 4], [3, 4]]}\n",
     14, 28, ["design.init.K must be rectangular: row 1 has 2 entries, row 0 has 4"]),
    ("  bounds: [-10, 10]\n", "  bounds: [-10, 10]\n  init: {u_ref: [1, 2, 3]}\n", 14, 17,
     ["design.init.u_ref must be 4 x 2", "or 2 (inputs)", "got 3"]),
    ("  bounds: [-10, 10]\n", "  bounds: [-10, 10]\n  init: {x_ref: [[0, 0, 0, 0]]}\n", 14, 17,
     ["design.init.x_ref must be 4 x 4", "got 1 x 4"]),
    ("  bounds: [-10, 10]\n", "  bounds: [-10, 10]\n  init: {K: [[1, 0, 20, 0], [0, 1, 0, 2]]}\n",
     14, 21, ["design.init.K[0][2] = 20 is outside design.bounds [-10, 10]"]),
    ("  bounds: [-10, 10]\n", "  bounds: [-10, 10]\n  init: {u: [0, 0]}\n", 14, 10,
     ["'u' is the plan of an open-loop design"]),
    ("  bounds: [-10, 10]\n", "  bounds: [-10, 10]\n  input_bounds: {ux: [0, 1]}\n", 14, 3,
     ["input_bounds belongs to open-loop designs"]),
    ("  bounds: [-10, 10]\n", "  bounds: [-10, 10]\n  knot_every: 0\n", 14, 15,
     ["design.knot_every must be an integer >= 1"]),
    ("  bounds: [-10, 10]\n", "  bounds: [-10, 10]\n  interpolation: cubic\n", 14, 18,
     ["design.interpolation must be one of hold, linear"]),
    # cost and planner
    ("exogenous:\n", "cost: {effort_weight: -1}\nexogenous:\n", 14, 23,
     ["cost.effort_weight must be >= 0"]),
    ("exogenous:\n", "cost: {effort: 1}\nexogenous:\n", 14, 8,
     ["unknown key 'effort' in cost", "did you mean 'effort_weight'"]),
    ("exogenous:\n", "planner: {method: cgx}\nexogenous:\n", 14, 19,
     ["planner.method must be one of cg, dr, nominal, mip", "did you mean 'cg'"]),
    ("exogenous:\n", "planner: {objective: worst}\nexogenous:\n", 14, 22,
     ["planner.objective must be one of mean, soft-worst"]),
    ("exogenous:\n", "planner: {max_rounds: 0}\nexogenous:\n", 14, 23,
     ["planner.max_rounds must be an integer >= 1"]),
    ("exogenous:\n", "planner: {initial_examples: 2.5}\nexogenous:\n", 14, 29,
     ["planner.initial_examples must be an integer"]),
    ("exogenous:\n", "planner: {smoothing: 0}\nexogenous:\n", 14, 22,
     ["planner.smoothing must be a positive number"]),
    ("exogenous:\n", "planner: {tolerance: -0.1}\nexogenous:\n", 14, 22,
     ["planner.tolerance must be a number >= 0"]),
    ("exogenous:\n", "planner: {seed: -1}\nexogenous:\n", 14, 17,
     ["planner.seed must be an integer >= 0"]),
    ("exogenous:\n", "planner: {seeds: 1}\nexogenous:\n", 14, 11,
     ["unknown key 'seeds' in planner", "did you mean 'seed'"]),
    # YAML-level problems
    ("name: demo", "name: demo\nname: other", 2, 1,
     ["duplicate key 'name' (first given on line 1)"]),
    ("name: demo", "name: !!python/object:os.system demo", 1, 7,
     ["unsupported YAML tag '!!python/object:os.system'", "safe_load"]),
    ("name: demo", "name: @demo", 1, 7, ["invalid YAML", "cannot start any token"]),
    ("horizon: 2.0", "horizon: .inf", 5, 17, ["time.horizon must be a finite number"]),
]


@pytest.mark.parametrize(("old", "new", "line", "column", "fragments"), CASES,
                         ids=[f"{c[1][:30]!r}" for c in CASES])
def test_located_errors(old, new, line, column, fragments):
    assert_error(variant(old, new), line, column, *fragments)


# ----------------------------------------------------------------------------- spec strings


def test_error_inside_a_double_quoted_spec_on_a_later_line():
    text = variant('spec: "near and G (abs(vx) <= 2)"',
                   'spec: "near and G (abs(vx) <= 2) and F (abs(vy) >= wind)"')
    # line 10: 'spec: "' is 7 columns, the string's 'wind' is at its column 45
    assert_error(text, 10, 52, "unknown signal 'wind'")


def test_error_inside_a_single_quoted_spec():
    text = variant('spec: "near and G (abs(vx) <= 2)"',
                   "spec: 'near and G (abs(vx) <= 2) and G (r < q)'")
    assert_error(text, 10, 45, "unknown signal 'q'")


def test_error_inside_a_block_literal_spec():
    text = variant('spec: "near and G (abs(vx) <= 2)"',
                   "spec: |\n  near and\n    G (abs(vx) <= 2) and\n    F (zz > 1)")
    # the literal starts on line 11; 'zz' is on line 13 after four spaces and 'F ('
    assert_error(text, 13, 8, "unknown signal 'zz'")


def test_error_inside_a_folded_spec():
    text = variant('spec: "near and G (abs(vx) <= 2)"',
                   "spec: >-\n  near and\n  G (abs(vx) <= 2) and\n  F (zz > 1)")
    # folding joins the lines with spaces; the position is still the one in the file
    assert_error(text, 13, 6, "unknown signal 'zz'")


def test_error_inside_a_multi_line_plain_spec():
    text = variant('spec: "near and G (abs(vx) <= 2)"',
                   "spec: near and\n  G (abs(vx) <= 2) and F (zz > 1)")
    assert_error(text, 11, 27, "unknown signal 'zz'")


def test_syntax_error_in_a_formula_is_located_in_the_file():
    text = variant('  near: "F (r <= 1)"', '  near: "F (r <= 1) andd G (r >= 0)"')
    err = assert_error(text, 9, 21, "unexpected 'andd'")
    assert str(err).splitlines()[1:] == ['      near: "F (r <= 1) andd G (r >= 0)"',
                                         "    " + " " * 20 + "^"]


def test_empty_spec_is_an_error():
    assert_error(variant('spec: "near and G (abs(vx) <= 2)"', 'spec: ""'), 10, 7,
                 "spec must not be empty")


# ----------------------------------------------------------------------------- formula graph

FORMULA_BASE = variant('  near: "F (r <= 1)"\nspec: "near and G (abs(vx) <= 2)"',
                       '  {formulas}\nspec: "{spec}"')


def with_formulas(formulas: str, spec: str = "a") -> str:
    return FORMULA_BASE.replace("{formulas}", formulas).replace("{spec}", spec)


def test_formulas_may_refer_to_each_other_in_any_order():
    text = with_formulas('b: "a and G (r >= 0)"\n  a: "F (r <= 1)"', "b or a")
    m = parse_mission(text)
    a = A.Eventually(A.Interval(), A.Predicate(A.Name("r"), "<=", A.Number(1.0)))
    b = A.And((a, A.Always(A.Interval(), A.Predicate(A.Name("r"), ">=", A.Number(0.0)))))
    assert m.formulas == {"b": b, "a": a} and m.spec == A.Or((b, a))
    assert m.formula_texts == {"b": "a and G (r >= 0)", "a": "F (r <= 1)"}


def test_two_formula_cycle_names_both_ends():
    text = with_formulas('a: "F (r <= 1) and b"\n  b: "G a"')
    # the reference to b in a: line 9, '  a: "' ends at column 6, 'b' is the string's 16th
    assert_error(text, 9, 22, "formula 'a' refers to 'b', which refers back to 'a'")


def test_longer_cycle_names_the_whole_chain():
    text = with_formulas('a: "b"\n  b: "c"\n  c: "not a"', "a")
    assert_error(text, 9, 7,
                 "formula 'a' refers to 'b', which refers to 'c', which refers back to 'a'")


def test_self_reference():
    assert_error(with_formulas('a: "F a"'), 9, 9, "formula 'a' refers to itself")


def test_unknown_formula_reference_in_a_formula():
    text = with_formulas('a: "F (r <= 1) and reachh"\n  reach: "G (r >= 0)"')
    assert_error(text, 9, 22, "unknown formula 'reachh' in formula 'a'",
                 "did you mean 'reach'")


def test_unknown_name_without_a_close_match_lists_what_exists():
    err = error_of(with_formulas('a: "F (r <= 1)"', "a and qqq"))
    assert (err.line, err.column) == (10, 14)
    assert "formulas: a" in err.message and "signals: px, py, r, t" in err.message


# ----------------------------------------------------------------------------- designs

OPEN_LOOP = variant("  kind: tracking\n  bounds: [-10, 10]\n",
                    "  kind: open-loop\n  input_bounds: {ux: [-1, 1], uy: [0, 2]}\n")


def test_open_loop_design_defaults_to_box_centres():
    m = parse_mission(OPEN_LOOP)
    d = m.design
    assert d.kind == "open-loop" and d.bounds is None
    assert d.input_bounds == {"ux": (-1.0, 1.0), "uy": (0.0, 2.0)}
    assert set(d.init) == {"u"}
    np.testing.assert_array_equal(d.init["u"], np.tile([0.0, 1.0], (4, 1)))


def test_open_loop_init_row_is_broadcast_over_knots_and_checked_per_input():
    text = variant("uy: [0, 2]}\n", "uy: [0, 2]}\n  init: {u: [0.5, 1.5]}\n", OPEN_LOOP)
    np.testing.assert_array_equal(parse_mission(text).design.init["u"],
                                  np.tile([0.5, 1.5], (4, 1)))
    text = variant("uy: [0, 2]}\n", "uy: [0, 2]}\n  init: {u: [0.5, 2.5]}\n", OPEN_LOOP)
    assert_error(text, 14, 19, "design.init.u[1] = 2.5 is outside design.input_bounds.uy [0, 2]")


def test_open_loop_needs_every_input_boxed():
    text = variant("{ux: [-1, 1], uy: [0, 2]}", "{ux: [-1, 1]}", OPEN_LOOP)
    assert_error(text, 13, 17, "must box every input; missing: uy")
    text = variant("{ux: [-1, 1], uy: [0, 2]}", "{ux: [-1, 1], uyy: [0, 2]}", OPEN_LOOP)
    assert_error(text, 13, 31, "unknown input 'uyy'", "did you mean 'uy'")
    text = variant("  kind: open-loop\n", "  kind: open-loop\n  bounds: [-1, 1]\n", OPEN_LOOP)
    assert_error(text, 13, 3, "'bounds' belongs to tracking designs")
    text = variant("uy: [0, 2]}\n", "uy: [0, 2]}\n  init: {K: [[0]]}\n", OPEN_LOOP)
    assert_error(text, 14, 10, "'K' belongs to a tracking design")


def test_tracking_init_shapes_knots_and_interpolation():
    text = variant(
        "  bounds: [-10, 10]\n",
        "  bounds: [-10, 10]\n  knot_every: 3\n  interpolation: linear\n"
        "  init:\n    K: [[1, 0, 2, 0], [0, 1, 0, 2]]\n    u_ref: [0.5, -0.5]\n"
        "    x_ref: [[0, 0, 0, 0], [1, 1, 0, 0], [2, 2, 0, 0]]\n",
    )
    d = parse_mission(text).design
    assert knot_count(4, 3, "linear") == 3
    assert (d.knot_every, d.interpolation) == (3, "linear")
    np.testing.assert_array_equal(d.init["K"], [[1, 0, 2, 0], [0, 1, 0, 2]])
    np.testing.assert_array_equal(d.init["u_ref"], [[0.5, -0.5]] * 3)
    assert d.init["x_ref"].shape == (3, 4)


def test_missing_tracking_arrays_start_at_zero_clipped_into_the_box():
    m = parse_mission(variant("bounds: [-10, 10]", "bounds: [1, 10]"))
    assert all((v == 1.0).all() for v in m.design.init.values())


# ----------------------------------------------------------------------------- YAML itself


def test_yaml_syntax_error_is_located():
    text = variant("  kind: tracking\n", "  kind: tracking\n bounds: [1, 2]\n")
    err = assert_error(text, 13, 2, "invalid YAML")
    assert "expected <block end>" in err.message


def test_unclosed_flow_mapping_is_reported_where_yaml_notices():
    # the flow mapping runs on into the next line's 'signals:', whose ':' is the problem
    text = variant("time: {horizon: 2.0, dt: 0.5}", "time: {horizon: 2.0, dt: 0.5")
    assert_error(text, 6, 8, "invalid YAML: expected ',' or '}', but got ':'")


def test_python_tags_are_rejected_and_never_run(tmp_path):
    marker = tmp_path / "ran"
    text = variant("name: demo", f"name: !!python/object/apply:os.system ['touch {marker}']")
    assert_error(text, 1, 7, "unsupported YAML tag '!!python/object/apply:os.system'")
    assert not marker.exists()
    text = variant("  disturbance: {wx: 0.1}", "  disturbance: !!python/object:dict {wx: 0.1}")
    assert_error(text, 16, 16, "unsupported YAML tag")


def test_custom_tags_are_rejected():
    assert_error(variant("dt: 0.5", "dt: !seconds 0.5"), 5, 26, "unsupported YAML tag '!seconds'")


def test_anchors_aliases_and_merge_keys_work_as_in_safe_load():
    text = variant("  initial_state: {px: [-1, 1], py: {lo: 0, hi: 2, nominal: 0.5}}",
                   "  initial_state: {px: &box [-1, 1], py: *box}")
    m = parse_mission(text)
    assert m.exogenous.initial_state == {"px": Box(-1, 1, 0), "py": Box(-1, 1, 0)}
    text = variant("time: {horizon: 2.0, dt: 0.5}",
                   "defaults: &t {horizon: 2.0}\ntime: {<<: *t, dt: 0.5}")
    assert_error(text, 5, 1, "unknown key 'defaults'")


def test_empty_document_and_non_mapping_root():
    assert_error("", 1, 1, "the mission file is empty")
    assert_error("# only a comment\n", 1, 1, "the mission file is empty")
    assert_error("- name: demo\n", 1, 1, "a mission file must be a mapping", "got a list")
    assert_error("demo\n", 1, 1, "a mission file must be a mapping")


def test_two_documents_are_an_error():
    assert_error(BASE + "---\nname: again\n", 17, 1,
                 "invalid YAML: expected a single document in the stream but found another")


# ----------------------------------------------------------------------------- files


def test_load_mission_reports_the_file(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(variant("dt: 0.5", "dt: 0"), encoding="utf-8")
    with pytest.raises(SpecError) as info:
        load_mission(path)
    assert info.value.source == str(path)
    assert str(info.value).startswith(f"{path}:5:26: time.dt must be a positive number")
    assert str(info.value).splitlines()[1] == "    time: {horizon: 2.0, dt: 0}"
    good = tmp_path / "good.yaml"
    good.write_text(BASE, encoding="utf-8")
    m = load_mission(good)
    assert m.source == str(good) and m.text == BASE


def test_load_mission_missing_file(tmp_path):
    with pytest.raises(SpecError, match="no such mission file"):
        load_mission(tmp_path / "nope.yaml")


def test_description_is_kept():
    m = parse_mission(variant("name: demo", "name: demo\ndescription: >\n  two\n  lines"))
    assert m.description == "two lines"


def test_nan_and_inf_are_rejected_in_boxes():
    assert_error(variant("px: [-1, 1]", "px: [-.inf, 1]"), 15, 24,
                 "exogenous.initial_state.px[0] (lo) must be a finite number")
    assert_error(variant("px: [-1, 1]", "px: [-1, .nan]"), 15, 28,
                 "exogenous.initial_state.px[1] (hi) must be a finite number")


def test_base_line_numbers_are_as_the_comments_say():
    # a guard for the hand-counted positions above
    starts = [line.split(":")[0].strip() for line in BASE.splitlines()]
    assert starts == ["name", "dynamics", "model", "params", "time", "signals", "r", "formulas",
                      "near", "spec", "design", "kind", "bounds", "exogenous", "initial_state",
                      "disturbance"]
