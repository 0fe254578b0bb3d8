"""Forward-Euler discretisation of the linear time-invariant models.

Independent checks: the continuous form (A, B, E) agrees with the model's exact discretisation
((expm(A dt) - I) / dt -> A as dt -> 0, by finite differences), and the Euler step is
x + dt (A x + B u + E w) written out in NumPy from stlpy's double integrator.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest

from stlcg_cli.dynamics.base import euler
from stlcg_cli.dynamics.registry import get_model
from stlcg_cli.errors import SpecError
from stlcg_cli.mission.loader import parse_mission

LINEAR = ["double-integrator-2d", "double-integrator-3d", "single-integrator", "cw-satellite"]


def params_of(model) -> dict[str, jnp.ndarray]:
    values = dict(model.params)
    if model.id == "cw-satellite":
        values["semi_major_axis"] = 7.0e6
    return {k: jnp.asarray(v, jnp.float64) for k, v in values.items()}


@pytest.mark.parametrize("model_id", LINEAR)
def test_the_continuous_form_is_the_exact_discretisations_derivative(model_id):
    model = get_model(model_id)
    params = params_of(model)
    A, B, E = (np.asarray(a) for a in model.continuous(params))
    h = 1e-4
    Ad, Bd, Ed = (np.asarray(a) for a in model.linear(params, h))
    np.testing.assert_allclose((Ad - np.eye(A.shape[0])) / h, A, atol=1e-3)
    np.testing.assert_allclose(Bd / h, B, atol=1e-3 * max(1.0, np.abs(B).max()))
    np.testing.assert_allclose(Ed / h, E, atol=1e-3 * max(1.0, np.abs(E).max()))


@pytest.mark.parametrize("model_id", LINEAR)
def test_euler_steps_are_x_plus_dt_times_the_derivative(model_id):
    model = get_model(model_id)
    params = params_of(model)
    A, B, E = (np.asarray(a) for a in model.continuous(params))
    rng = np.random.default_rng(0)
    x, u, w = (rng.normal(size=n) for n in (len(model.states), len(model.inputs),
                                             len(model.disturbances)))
    dt = 0.7
    step = euler(model).discretize(params, dt)
    want = x + dt * (A @ x + B @ u + E @ w)
    np.testing.assert_allclose(np.asarray(step(jnp.asarray(x), jnp.asarray(u),
                                                jnp.asarray(w))), want, rtol=1e-12)


def test_stlpys_double_integrator():
    # stlpy (systems/linear.py): A = [[I, dt I], [0, I]], B = [[0], [dt I]] with dt = 1
    model = euler(get_model("double-integrator-2d"))
    Ad, Bd, _ = (np.asarray(a) for a in model.linear({"mass": jnp.asarray(1.0)}, 1.0))
    eye, zero = np.eye(2), np.zeros((2, 2))
    np.testing.assert_array_equal(Ad, np.block([[eye, eye], [zero, eye]]))
    np.testing.assert_array_equal(Bd, np.vstack([zero, eye]))


MISSION = """
name: e
dynamics: {model: MODEL, discretization: HOW}
time: {horizon: 2.0, dt: 1.0}
spec: "F (px >= 1)"
design: {kind: open-loop, input_bounds: INPUTS}
"""


def test_the_mission_key_selects_euler_and_refuses_what_cannot_be():
    text = MISSION.replace("MODEL", "double-integrator-2d").replace(
        "INPUTS", "{ux: [-1, 1], uy: [-1, 1]}")
    assert "Euler" in parse_mission(text.replace("HOW", "euler")).model.summary
    assert "Euler" not in parse_mission(text.replace("HOW", "exact")).model.summary
    with pytest.raises(SpecError, match="did you mean 'euler'") as err:
        parse_mission(text.replace("HOW", "eular"))
    assert err.value.line == 3
    dubins = MISSION.replace("MODEL", "dubins").replace("HOW", "euler").replace(
        "INPUTS", "{v: [0, 1], omega: [-1, 1]}")
    with pytest.raises(SpecError, match="no continuous-time form"):
        parse_mission(dubins)
