"""Simulation of missions: against independent NumPy loops, and jit/vmap/grad contracts."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.linalg import expm

import stlcg_cli as stl
from stlcg_cli.mission.loader import parse_mission
from stlcg_cli.mission.simulate import (
    affine_states,
    effort,
    initial_theta,
    robustness_fn,
    rollout_fn,
    simulate,
    table_names,
)
from stlcg_cli.mission.spaces import chi_from_values, design_space, exogenous_space, split_chi

DI_OPEN_LOOP = """
name: di-open-loop
dynamics: {model: double-integrator-2d, params: {mass: 2.0}}
time: {horizon: 2.0, dt: 0.5}
initial_state: {py: 0.5}
signals: {r: "norm(px, py)"}
spec: "F (px >= 0.1)"
design:
  kind: open-loop
  input_bounds: {ux: [-1, 1], uy: [-1, 1]}
  knot_every: 2
  interpolation: linear
  init: {u: [[1.0, 0.0], [0.0, -1.0], [0.5, 0.5]]}
exogenous:
  initial_state: {px: [-0.2, 0.2]}
  params: {mass: [1.5, 2.5]}
  disturbance: {wx: 0.1}
"""

CW_TRACKING = """
name: cw-tracking
dynamics: {model: cw-satellite, params: {semi_major_axis: 353.0e3, mass: 500.0}}
time: {horizon: 20.0, dt: 2.0}
signals: {r: "norm(px, py, pz)", v: "norm(vx, vy, vz)"}
formulas:
  reach: "F (r <= 0.1)"
  slow: "G (v <= 3)"
spec: "reach and slow"
design:
  kind: tracking
  bounds: [-100, 100]
  knot_every: 3
  init: {K: [[5, 0, 0, 20, 0, 0], [0, 5, 0, 0, 20, 0], [0, 0, 5, 0, 0, 20]]}
exogenous:
  initial_state: {px: [10, 13], py: [10, 13], pz: [-3, 3], vx: [-1, 1], vy: [-1, 1], vz: [-1, 1]}
cost: {effort_weight: 5.0e-5}
"""


@pytest.fixture(scope="module")
def di():
    return parse_mission(DI_OPEN_LOOP, "di.yaml")


@pytest.fixture(scope="module")
def cw():
    return parse_mission(CW_TRACKING, "cw.yaml")


def test_chi_layout_and_split(di):
    space = exogenous_space(di)
    assert space.names[:2] == ("px", "mass")
    assert space.names[2:] == tuple(f"wx[{k}]" for k in range(4))
    assert space.components() == ["px", "mass", "wx"]
    np.testing.assert_allclose(space.nominal, [0.0, 2.0, 0, 0, 0, 0])
    chi = chi_from_values(space, {"px": 0.1, "mass": 1.5, "wx": [0.0, 0.1, -0.1, 0.05]})
    x0, params, w = split_chi(di, space, jnp.asarray(chi))
    np.testing.assert_allclose(x0, [0.1, 0.5, 0.0, 0.0])
    assert float(params["mass"]) == 1.5
    np.testing.assert_allclose(w, [[0, 0], [0.1, 0], [-0.1, 0], [0.05, 0]])


def test_chi_values_are_checked(di):
    space = exogenous_space(di)
    with pytest.raises(stl.SpecError, match="did you mean 'px'"):
        chi_from_values(space, {"pxx": 0.0})
    with pytest.raises(stl.SpecError, match="outside its box"):
        chi_from_values(space, {"px": 0.3})
    chi = chi_from_values(space, {"px": 0.3}, allow_outside=True)
    assert chi[0] == 0.3
    with pytest.raises(stl.SpecError, match="list of 4"):
        chi_from_values(space, {"wx": [0.0, 0.1]})


def _numpy_double_integrator(x0, us, ws, mass, dt):
    xs = [np.asarray(x0, float)]
    for u, w in zip(us, ws):
        p, v = xs[-1][:2], xs[-1][2:]
        a = (u + w) / mass
        xs.append(np.concatenate([p + v * dt + 0.5 * a * dt**2, v + a * dt]))
    return np.array(xs)


def test_open_loop_linear_knots_match_numpy(di):
    theta = initial_theta(di)
    knots = np.asarray(theta["u"])
    # knot_every = 2, linear: steps 0..4 sit at knots 0, 0.5, 1, 1.5, 2
    expected_u = np.array([knots[0], (knots[0] + knots[1]) / 2, knots[1],
                           (knots[1] + knots[2]) / 2, knots[2]])
    space = exogenous_space(di)
    chi = chi_from_values(space, {"px": -0.1, "mass": 2.5, "wx": [0.1, -0.1, 0.0, 0.05]})
    r = jax.jit(rollout_fn(di))(theta, jnp.asarray(chi))
    np.testing.assert_allclose(r.inputs, expected_u, rtol=1e-12)
    ws = np.zeros((4, 2))
    ws[:, 0] = [0.1, -0.1, 0.0, 0.05]
    ref = _numpy_double_integrator([-0.1, 0.5, 0, 0], expected_u[:4], ws, 2.5, 0.5)
    np.testing.assert_allclose(r.states, ref, rtol=1e-12, atol=1e-12)
    names = table_names(di)
    np.testing.assert_allclose(r.table[:, names.index("t")], [0, 0.5, 1.0, 1.5, 2.0])
    np.testing.assert_allclose(r.table[:, names.index("r")], np.hypot(ref[:, 0], ref[:, 1]))
    np.testing.assert_allclose(effort(di, r), 0.5 * np.abs(expected_u[:4]).sum())


def _cw_matrices(n, m, dt):
    A = np.zeros((6, 6))
    A[:3, 3:] = np.eye(3)
    A[3, 0], A[3, 4], A[4, 3], A[5, 2] = 3 * n**2, 2 * n, -2 * n, -(n**2)
    B = np.vstack([np.zeros((3, 3)), np.eye(3) / m])
    M = expm(np.block([[A, B], [np.zeros((3, 9))]]) * dt)
    return M[:6, :6], M[:6, 6:]


def test_tracking_law_matches_numpy_loop(cw):
    rng = np.random.default_rng(3)
    space = design_space(cw)
    assert space.knots == 4  # ceil(10 / 3) held knots
    theta = {k: jnp.asarray(v) for k, v in space.init.items()}
    theta["u_ref"] = jnp.asarray(rng.normal(size=(4, 3)))
    theta["x_ref"] = jnp.asarray(rng.normal(size=(4, 6)))
    chi = exogenous_space(cw).nominal + np.array([0.5, -0.3, 1.0, 0.2, -0.1, 0.3])
    r = rollout_fn(cw)(theta, jnp.asarray(chi))
    Ad, Bd = _cw_matrices(np.sqrt(3.986e14 / 353e3**3), 500.0, 2.0)
    K = np.asarray(theta["K"])
    x = chi.copy()
    for k in range(11):
        knot = min(k // 3, 3)
        u = np.asarray(theta["u_ref"][knot]) - K @ (x - np.asarray(theta["x_ref"][knot]))
        np.testing.assert_allclose(r.states[k], x, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(r.inputs[k], u, rtol=1e-9, atol=1e-9)
        x = Ad @ x + Bd @ u


def test_robustness_matches_library_on_exported_signals(cw):
    theta = initial_theta(cw)
    chis = np.stack([exogenous_space(cw).nominal, exogenous_space(cw).lower])
    out = simulate(cw, theta, chis)
    names = table_names(cw)
    for b in range(2):
        signals = {n: out["table"][b][:, i] for i, n in enumerate(names)}
        expected = stl.robustness(cw.spec, signals, dt=cw.dt)
        assert out["robustness"][b] == pytest.approx(expected, rel=1e-12, abs=1e-12)
        reach = stl.robustness(cw.formulas["reach"], signals, dt=cw.dt)
        assert out["formulas"][b][0] == pytest.approx(reach, rel=1e-12, abs=1e-12)


def test_jit_vmap_grad_contracts(cw):
    theta = initial_theta(cw)
    space = exogenous_space(cw)
    rng = np.random.default_rng(0)
    chis = rng.uniform(space.lower, space.upper, size=(5, space.size))
    f = robustness_fn(cw, smoothing=50.0)
    eager = np.array([float(f(theta, jnp.asarray(c))) for c in chis])
    batched = np.asarray(jax.jit(jax.vmap(f, in_axes=(None, 0)))(theta, jnp.asarray(chis)))
    np.testing.assert_allclose(batched, eager, rtol=1e-10, atol=1e-12)
    g_theta, g_chi = jax.grad(f, argnums=(0, 1))(theta, jnp.asarray(chis[0]))
    assert all(np.isfinite(np.asarray(v)).all() for v in g_theta.values())
    assert np.isfinite(np.asarray(g_chi)).all()
    # central finite differences in float64 on chi
    eps = 1e-6
    for i in range(space.size):
        e = np.zeros(space.size)
        e[i] = eps
        up = float(f(theta, jnp.asarray(chis[0] + e)))
        down = float(f(theta, jnp.asarray(chis[0] - e)))
        fd = (up - down) / (2 * eps)
        assert float(g_chi[i]) == pytest.approx(fd, rel=1e-4, abs=1e-6)


@pytest.mark.parametrize("steps", [1, 7, 10, 23, 100])
def test_affine_states_match_the_recurrence(steps):
    rng = np.random.default_rng(steps)
    n = 4
    Phi = np.eye(n) + 0.1 * rng.normal(size=(n, n))
    x0 = rng.normal(size=n)
    drive = rng.normal(size=(steps, n))
    expected = [x0]
    for k in range(steps):
        expected.append(Phi @ expected[-1] + drive[k])
    got = affine_states(jnp.asarray(Phi), jnp.asarray(x0), jnp.asarray(drive))
    assert got.shape == (steps + 1, n)
    np.testing.assert_allclose(np.asarray(got), np.stack(expected), rtol=1e-11, atol=1e-11)


def _stepwise(mission):
    """The same mission simulated step by step through the model's ``discretize`` (the model
    without its ``linear`` form, so the blocked affine path is not taken)."""
    return dataclasses.replace(mission, model=dataclasses.replace(mission.model, linear=None))


@pytest.mark.parametrize("name", ["di", "cw"])
def test_blocked_linear_rollout_matches_the_stepwise_one_with_gradients(name, request):
    mission = request.getfixturevalue(name)
    rng = np.random.default_rng(7)
    space = design_space(mission)
    theta = {k: jnp.asarray(np.clip(v + 0.3 * rng.normal(size=np.shape(v)), space.lower[k],
                                    space.upper[k]))
             for k, v in space.init.items()}
    chi_space = exogenous_space(mission)
    chi = jnp.asarray(rng.uniform(chi_space.lower, chi_space.upper))
    fast, slow = rollout_fn(mission), rollout_fn(_stepwise(mission))
    for a, b in zip(fast(theta, chi), slow(theta, chi)):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-10, atol=1e-10)

    def loss(fn):
        return lambda th, c: jnp.sum(jnp.sin(fn(th, c).table))

    g_fast = jax.grad(loss(fast), argnums=(0, 1))(theta, chi)
    g_slow = jax.grad(loss(slow), argnums=(0, 1))(theta, chi)
    for a, b in zip(jax.tree.leaves(g_fast), jax.tree.leaves(g_slow)):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-8, atol=1e-8)
