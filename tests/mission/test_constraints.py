"""Hard constraints as functions of a signal table, against a NumPy reference per constraint
(float64: tests/conftest.py)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from stlcg_cli.mission.constraints import constraint_traces_fn, constraint_values_fn, margins
from stlcg_cli.mission.loader import parse_mission
from stlcg_cli.mission.simulate import table_names

# bare signals (read by one gather) between expressions (computed one by one), one- and
# two-sided, windowed and not: the result must keep the file's order
MISSION = """\
name: mixed
dynamics: {model: double-integrator-2d}
time: {horizon: 2.0, dt: 0.25}
spec: "F (px >= 1)"
design: {kind: open-loop, input_bounds: {ux: [-1, 1], uy: [-1, 1]}}
constraints:
  arena: {expr: px, bounds: [-1, 1]}
  sum: {expr: 'px + 2 * py', bounds: [null, 0.5]}
  speed: {expr: vy, bounds: [-0.5, null]}
  late: {expr: 'py - t', bounds: [-2, 0], window: [0.5, 1.5]}
  tail: {expr: ux, bounds: [null, 0.25], window: [1.0, inf]}
"""

#: Each constraint's value at every step, in NumPy, from the table's columns.
REFERENCE = {
    "arena": lambda c: c["px"],
    "sum": lambda c: c["px"] + 2 * c["py"],
    "speed": lambda c: c["vy"],
    "late": lambda c: c["py"] - c["t"],
    "tail": lambda c: c["ux"],
}


def reference_traces(mission, table: np.ndarray) -> np.ndarray:
    columns = {name: table[:, i] for i, name in enumerate(table_names(mission))}
    rows = []
    for name, con in mission.constraints.items():
        value = REFERENCE[name](columns)
        sides = [value - con.lo if con.lo is not None else np.full_like(value, np.inf),
                 con.hi - value if con.hi is not None else np.full_like(value, np.inf)]
        margin = np.minimum(*sides)
        steps = np.arange(len(value))
        rows.append(np.where((steps >= con.first) & (steps <= con.last), margin, np.inf))
    return np.stack(rows)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_traces_match_the_reference_in_file_order(seed):
    mission = parse_mission(MISSION, "m.yaml")
    names = table_names(mission)
    table = np.random.default_rng(seed).normal(size=(mission.steps + 1, len(names)))
    traces = np.asarray(constraint_traces_fn(mission, names)(jnp.asarray(table)))
    values = np.asarray(constraint_values_fn(mission, names)(jnp.asarray(table)))
    exact = np.asarray(margins(jnp.asarray(traces)))
    expected = reference_traces(mission, table)
    np.testing.assert_array_equal(traces, expected)
    columns = {name: table[:, i] for i, name in enumerate(names)}
    np.testing.assert_allclose(values, np.stack([REFERENCE[n](columns)
                                                 for n in mission.constraints]))
    np.testing.assert_array_equal(exact, expected.min(axis=1))


def test_gradients_reach_only_the_column_a_bare_constraint_reads():
    mission = parse_mission(MISSION, "m.yaml")
    names = table_names(mission)
    traces_of = constraint_traces_fn(mission, names)
    px = names.index("px")
    table = jnp.zeros((mission.steps + 1, len(names))).at[3, px].set(0.5)
    grad = np.asarray(jax.grad(lambda x: traces_of(x)[0, 3])(table))  # arena at step 3
    expected = np.zeros_like(grad)
    expected[3, px] = -1.0  # the margin is the upper side's, 1 - px
    np.testing.assert_array_equal(grad, expected)
