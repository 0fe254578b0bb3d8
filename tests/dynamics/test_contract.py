"""Contract tests for every dynamics model the registry can load.

Every test is parametrised over ``all_models()`` so that a new built-in or plugin model is
covered automatically.  The physics check (agreement with an independent integration) uses
right-hand sides written here in NumPy from the equations of motion, not the package's own
code; a built-in without such a reference fails ``test_every_builtin_has_a_reference``.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from stlcg_cli.dynamics import all_models
from stlcg_cli.dynamics.base import Model
from stlcg_cli.dynamics.registry import BUILTINS

MODELS: list[Model] = all_models()
MODEL_IDS = [m.id for m in MODELS]
by_model = pytest.mark.parametrize("model", MODELS, ids=MODEL_IDS)
_WITH_PARAMS = [m for m in MODELS if m.params]
_LINEAR = [m for m in MODELS if m.linear is not None]
by_model_with_params = pytest.mark.parametrize(
    "model", _WITH_PARAMS, ids=[m.id for m in _WITH_PARAMS]
)
by_linear_model = pytest.mark.parametrize("model", _LINEAR, ids=[m.id for m in _LINEAR])

MU_EARTH = 3.986e14


# --------------------------------------------------------------------------------- helpers


@dataclass(frozen=True)
class Scales:
    """Typical magnitudes for random test points, and the sample time to use."""

    state: np.ndarray
    inputs: np.ndarray
    dist: np.ndarray
    dt: float


def scales(model: Model) -> Scales:
    n, m, nw = len(model.states), len(model.inputs), len(model.disturbances)
    if model.id == "cw-satellite":  # metres and m/s; thrust in N on a 500 kg chaser
        return Scales(np.array([10.0] * 3 + [0.1] * 3), np.ones(3), 0.1 * np.ones(3), 2.0)
    if model.id == "dubins":
        return Scales(np.array([1.0, 1.0, np.pi]), np.array([0.3, 0.5]), 0.05 * np.ones(2), 0.1)
    if model.id.startswith("double-integrator"):
        d = n // 2
        return Scales(np.array([1.0] * d + [0.5] * d), np.ones(m), 0.1 * np.ones(nw), 0.1)
    return Scales(np.ones(n), 0.5 * np.ones(m), 0.1 * np.ones(nw), 0.1)


def rng_for(model: Model, salt: str = "") -> np.random.Generator:
    return np.random.default_rng(zlib.crc32(f"{model.id}/{salt}".encode()))


def random_point(model: Model, rng: np.random.Generator, batch: tuple[int, ...] = ()):
    s = scales(model)
    x = rng.normal(size=(*batch, len(model.states))) * s.state
    u = rng.normal(size=(*batch, len(model.inputs))) * s.inputs
    w = rng.normal(size=(*batch, len(model.disturbances))) * s.dist
    return jnp.asarray(x), jnp.asarray(u), jnp.asarray(w)


def jparams(values: Mapping[str, float]) -> dict[str, jax.Array]:
    return {k: jnp.asarray(v, dtype=jnp.float64) for k, v in values.items()}


def default_params(model: Model) -> dict[str, jax.Array]:
    return jparams(model.params)


def simulate(model: Model, dt: float):
    """(x0, us, ws, params) -> stacked states x_1..x_T, via lax.scan."""

    def run(x0, us, ws, params):
        step = model.discretize(params, dt)

        def body(x, uw):
            nxt = step(x, *uw)
            return nxt, nxt

        _, xs = jax.lax.scan(body, x0, (us, ws))
        return xs

    return run


# ----------------------------------------------------------------------------- metadata


@by_model
def test_metadata(model: Model):
    for names in (model.states, model.inputs, model.disturbances):
        assert isinstance(names, tuple)
        assert all(isinstance(n, str) and n for n in names)
        assert len(set(names)) == len(names)
    assert len(model.states) >= 1 and len(model.inputs) >= 1
    assert set(model.param_docs) <= set(model.params)
    for value in model.params.values():
        assert isinstance(value, (int, float))


# ------------------------------------------------------------------------ 1. shapes/dtypes


@by_model
def test_step_shape_and_dtype(model: Model):
    x, u, w = random_point(model, rng_for(model, "shape"))
    dt = scales(model).dt
    out = model.step(x, u, w, default_params(model), dt)
    assert out.shape == (len(model.states),)
    assert out.dtype == jnp.float64
    out2 = model.discretize(default_params(model), dt)(x, u, w)
    assert out2.shape == (len(model.states),)
    assert out2.dtype == jnp.float64
    np.testing.assert_array_equal(np.asarray(out), np.asarray(out2))


@by_model
def test_step_accepts_plain_float_params_and_zero_inputs(model: Model):
    n, m, nw = len(model.states), len(model.inputs), len(model.disturbances)
    out = model.step(
        jnp.zeros(n), jnp.zeros(m), jnp.zeros(nw), dict(model.params), scales(model).dt
    )
    assert out.shape == (n,)
    assert np.all(np.isfinite(np.asarray(out)))


# --------------------------------------------------------------------- 2. jit / vmap / scan


@by_model
def test_jit_matches_eager(model: Model):
    x, u, w = random_point(model, rng_for(model, "jit"))
    dt = scales(model).dt
    params = default_params(model)
    eager = np.asarray(model.step(x, u, w, params, dt))
    jit_step = np.asarray(jax.jit(model.discretize(params, dt))(x, u, w))
    jit_all = np.asarray(jax.jit(model.step, static_argnums=4)(x, u, w, params, dt))
    scale = np.max(np.abs(eager)) + 1.0
    np.testing.assert_allclose(jit_step, eager, rtol=1e-12, atol=1e-14 * scale)
    np.testing.assert_allclose(jit_all, eager, rtol=1e-12, atol=1e-14 * scale)


@by_model
def test_vmap_matches_loop(model: Model):
    X, U, W = random_point(model, rng_for(model, "vmap"), batch=(7,))
    dt = scales(model).dt
    step = model.discretize(default_params(model), dt)
    batched = np.asarray(jax.vmap(step)(X, U, W))
    looped = np.stack([np.asarray(step(X[i], U[i], W[i])) for i in range(X.shape[0])])
    assert batched.shape == (7, len(model.states))
    np.testing.assert_allclose(batched, looped, rtol=1e-12, atol=1e-14 * (np.abs(looped).max() + 1))


@by_model_with_params
def test_vmap_over_params_matches_loop(model: Model):
    rng = rng_for(model, "vmap-params")
    x, u, w = random_point(model, rng)
    dt = scales(model).dt
    k = 5
    factors = {name: rng.uniform(0.8, 1.25, size=k) for name in model.params}
    batch = {name: jnp.asarray(v * factors[name]) for name, v in model.params.items()}
    batched = np.asarray(jax.vmap(lambda p: model.step(x, u, w, p, dt))(batch))
    looped = np.stack(
        [np.asarray(model.step(x, u, w, {n: batch[n][i] for n in batch}, dt)) for i in range(k)]
    )
    np.testing.assert_allclose(batched, looped, rtol=1e-11, atol=1e-13 * (np.abs(looped).max() + 1))


@by_model
def test_scan_simulation_is_finite_and_matches_loop(model: Model):
    rng = rng_for(model, "scan")
    s = scales(model)
    T = 50
    x0, _, _ = random_point(model, rng)
    _, us, ws = random_point(model, rng, batch=(T,))
    params = default_params(model)
    xs = np.asarray(jax.jit(simulate(model, s.dt))(x0, us, ws, params))
    assert xs.shape == (T, len(model.states))
    assert np.all(np.isfinite(xs))
    step = jax.jit(model.discretize(params, s.dt))
    x = x0
    loop = []
    for k in range(T):
        x = step(x, us[k], ws[k])
        loop.append(np.asarray(x))
    np.testing.assert_allclose(xs, np.stack(loop), rtol=1e-10, atol=1e-12 * (np.abs(xs).max() + 1))


# ------------------------------------------------------------------------- 3. gradients

#: Extra parameter points at which gradients are checked, besides each model's defaults.
EXTRA_PARAM_POINTS: dict[str, list[dict[str, float]]] = {
    "cw-satellite": [
        {"semi_major_axis": 353e3},  # the paper's orbit, n ~ 0.0952 rad/s
        {"mean_motion": 0.0011, "mass": 120.0},  # explicit n overrides a
    ],
    "double-integrator-2d": [{"mass": 2.5}],
    "double-integrator-3d": [{"mass": 0.4}],
}


def param_points(model: Model) -> list[dict[str, float]]:
    base = dict(model.params)
    return [base] + [{**base, **extra} for extra in EXTRA_PARAM_POINTS.get(model.id, [])]


def _central_fd(f: Callable[[jax.Array], jax.Array], z: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Central differences of scalar f at the flat vector z with per-entry steps h.

    The fourth-order central stencil (f(-2h) - 8 f(-h) + 8 f(h) - f(2h)) / 12h lets h be
    large enough (1e-3 of the typical magnitude) that float64 round-off in f, which grows
    with |f| over a 20-step rollout, stays far below the 1e-5 tolerance.  All perturbed
    points go through one vmapped, jitted call.
    """
    eye = np.diag(h)
    stencil = np.concatenate([z + k * eye for k in (-2, -1, 1, 2)])
    vals = np.asarray(f(jnp.asarray(stencil))).reshape(4, len(z))
    return (vals[0] - 8 * vals[1] + 8 * vals[2] - vals[3]) / (12 * h)


def _assert_grad_close(name: str, g, fd):
    g = np.asarray(g)
    assert np.all(np.isfinite(g)), f"non-finite gradient w.r.t. {name}: {g}"
    atol = 1e-8 * (np.abs(fd).max() + 1e-300)
    np.testing.assert_allclose(g, fd, rtol=1e-5, atol=atol, err_msg=f"gradient w.r.t. {name}")


@by_model
def test_gradients_finite_and_match_finite_differences(model: Model):
    rng = rng_for(model, "grad")
    s = scales(model)
    T = 20
    n, m, nw = len(model.states), len(model.inputs), len(model.disturbances)
    names = list(model.params)
    x0, _, _ = random_point(model, rng)
    _, us, ws = random_point(model, rng, batch=(T,))
    weights = jnp.asarray(rng.normal(size=n))
    sx = jnp.asarray(s.state)
    run = simulate(model, s.dt)

    def loss(x0, us, ws, params):
        xT = run(x0, us, ws, params)[-1] / sx
        return jnp.sum(weights * xT) + 0.5 * jnp.sum(xT**2) + jnp.sum(jnp.sin(xT))

    # The same loss of one flat vector (x0, us, ws, params...), for the finite differences.
    cuts = np.cumsum([n, T * m, T * nw])

    def loss_flat(z):
        params = {k: z[cuts[2] + i] for i, k in enumerate(names)}
        return loss(
            z[: cuts[0]],
            z[cuts[0] : cuts[1]].reshape(T, m),
            z[cuts[1] : cuts[2]].reshape(T, nw),
            params,
        )

    grad = jax.jit(jax.grad(loss, argnums=(0, 1, 2, 3)))
    batched_loss = jax.jit(jax.vmap(loss_flat))
    for point in param_points(model):
        params = jparams(point)
        gx, gu, gw, gp = grad(x0, us, ws, params)
        assert gx.shape == x0.shape and gu.shape == us.shape and gw.shape == ws.shape
        assert set(gp) == set(params)

        pvals = np.array([point[k] for k in names], dtype=np.float64)
        z = np.concatenate([np.asarray(x0), np.asarray(us).ravel(), np.asarray(ws).ravel(), pvals])
        h = np.concatenate(
            [
                1e-3 * s.state,
                np.tile(1e-3 * s.inputs, T),
                np.tile(1e-3 * s.dist, T),
                np.where(pvals != 0, 1e-3 * np.abs(pvals), 1e-3),
            ]
        )
        fd = _central_fd(batched_loss, z, h)
        _assert_grad_close(f"x0 at {point}", gx, fd[: cuts[0]])
        _assert_grad_close(f"inputs at {point}", gu, fd[cuts[0] : cuts[1]].reshape(T, m))
        if nw:
            _assert_grad_close(f"disturbances at {point}", gw, fd[cuts[1] : cuts[2]].reshape(T, nw))
        f0 = abs(float(loss(x0, us, ws, params)))
        for i, name in enumerate(names):
            g = np.asarray(gp[name])
            assert np.isfinite(g), f"non-finite gradient w.r.t. param {name} at {point}"
            if pvals[i] == 0.0:
                continue  # a sentinel (e.g. mean_motion = 0 means "derive it"): a kink
            np.testing.assert_allclose(
                g,
                fd[cuts[2] + i],
                rtol=1e-5,
                atol=1e-10 * f0 / abs(pvals[i]),
                err_msg=f"gradient w.r.t. param {name} at {point}",
            )


# ------------------------------------------------------ 4. independent physical reference


def cw_rhs(n: float, mass: float):
    def rhs(t, s, u, w):
        x, _y, z, vx, vy, vz = s
        f = (np.asarray(u) + np.asarray(w)) / mass
        return [
            vx,
            vy,
            vz,
            3 * n**2 * x + 2 * n * vy + f[0],
            -2 * n * vx + f[1],
            -(n**2) * z + f[2],
        ]

    return rhs


def double_integrator_rhs(dims: int, mass: float):
    def rhs(t, s, u, w):
        v = s[dims:]
        return np.concatenate([v, (np.asarray(u) + np.asarray(w)) / mass])

    return rhs


def single_integrator_rhs():
    def rhs(t, s, u, w):
        return np.asarray(u) + np.asarray(w)

    return rhs


def unicycle_rhs():
    def rhs(t, s, u, w):
        _, _, h = s
        v, omega = u
        return [v * np.cos(h) + w[0], v * np.sin(h) + w[1], omega]

    return rhs


@dataclass(frozen=True)
class Case:
    model_id: str
    name: str
    params: dict[str, float]  # overrides of the defaults
    dt: float
    rhs: Callable  # (t, s, u, w) -> ds/dt, NumPy


def _n(a: float, mu: float = MU_EARTH) -> float:
    return float(np.sqrt(mu / a**3))


N_PAPER = _n(353e3)  # ~0.0952 rad/s

REFERENCE_CASES = [
    Case(
        "cw-satellite", "paper-a353km-dt2", {"semi_major_axis": 353e3}, 2.0, cw_rhs(N_PAPER, 500.0)
    ),
    Case(
        "cw-satellite",
        "leo-a6731km-dt2",
        {"semi_major_axis": 6.731e6},
        2.0,
        cw_rhs(_n(6.731e6), 500.0),
    ),
    Case(
        "cw-satellite",
        "leo-a6731km-dt30-mass80",
        {"semi_major_axis": 6.731e6, "mass": 80.0},
        30.0,
        cw_rhs(_n(6.731e6), 80.0),
    ),
    # mean_motion given explicitly overrides the semi-major axis (a stays at LEO here).
    Case(
        "cw-satellite",
        "mean-motion-override",
        {"semi_major_axis": 6.731e6, "mean_motion": N_PAPER},
        2.0,
        cw_rhs(N_PAPER, 500.0),
    ),
    Case(
        "cw-satellite",
        "mean-motion-override-geo",
        {"mean_motion": 7.292e-5},
        60.0,
        cw_rhs(7.292e-5, 500.0),
    ),
    Case("double-integrator-2d", "mass1", {}, 0.1, double_integrator_rhs(2, 1.0)),
    Case(
        "double-integrator-2d", "mass2.5-dt0.5", {"mass": 2.5}, 0.5, double_integrator_rhs(2, 2.5)
    ),
    Case("double-integrator-3d", "mass1", {}, 0.1, double_integrator_rhs(3, 1.0)),
    Case(
        "double-integrator-3d", "mass0.4-dt0.25", {"mass": 0.4}, 0.25, double_integrator_rhs(3, 0.4)
    ),
    Case("single-integrator", "dt0.1", {}, 0.1, single_integrator_rhs()),
    Case("single-integrator", "dt1", {}, 1.0, single_integrator_rhs()),
    Case("dubins", "turtlebot-dt0.1", {}, 0.1, unicycle_rhs()),
]

_MODELS_BY_ID = {m.id: m for m in MODELS}


def test_every_builtin_has_a_reference():
    covered = {c.model_id for c in REFERENCE_CASES}
    missing = sorted(set(BUILTINS) - covered)
    assert not missing, f"built-in models without an independent reference: {missing}"


def _reference_inputs(model: Model, rng: np.random.Generator, steps: int):
    s = scales(model)
    x0 = rng.normal(size=len(model.states)) * s.state
    us = rng.normal(size=(steps, len(model.inputs))) * s.inputs
    ws = rng.normal(size=(steps, len(model.disturbances))) * s.dist
    if model.id == "dubins":  # moderate Turtlebot inputs: v ~ 0.3 m/s, omega ~ 0.5 rad/s
        us = np.column_stack(
            [
                rng.uniform(0.2, 0.4, steps),
                rng.uniform(0.3, 0.7, steps) * rng.choice([-1, 1], steps),
            ]
        )
    return x0, us, ws


def _integrate(rhs, x0, us, ws, dt):
    states = []
    x = np.asarray(x0, dtype=np.float64)
    for u, w in zip(us, ws):
        sol = solve_ivp(rhs, (0.0, dt), x, method="DOP853", rtol=1e-12, atol=1e-12, args=(u, w))
        assert sol.success, sol.message
        x = sol.y[:, -1]
        states.append(x)
    return np.stack(states)


@pytest.mark.parametrize(
    "case", REFERENCE_CASES, ids=[f"{c.model_id}-{c.name}" for c in REFERENCE_CASES]
)
@pytest.mark.parametrize("steps", [1, 10])
def test_agrees_with_independent_integration(case: Case, steps: int):
    assert case.model_id in _MODELS_BY_ID, f"{case.model_id} is not registered"
    model = _MODELS_BY_ID[case.model_id]
    rng = rng_for(model, f"ref/{case.name}/{steps}")
    x0, us, ws = _reference_inputs(model, rng, steps)
    params = jparams({**model.params, **case.params})
    step = jax.jit(model.discretize(params, case.dt))
    x = jnp.asarray(x0)
    got = []
    for u, w in zip(us, ws):
        x = step(x, jnp.asarray(u), jnp.asarray(w))
        got.append(np.asarray(x))
    got = np.stack(got)
    expected = _integrate(case.rhs, x0, us, ws, case.dt)
    scale = np.abs(expected).max()
    np.testing.assert_allclose(
        got,
        expected,
        rtol=1e-6,
        atol=1e-9 * scale,
        err_msg=f"{case.model_id} {case.name}, {steps} steps",
    )


def test_cw_mean_motion_override_equals_derived_orbit():
    model = _MODELS_BY_ID["cw-satellite"]
    x, u, w = random_point(model, rng_for(model, "override"))
    derived = model.step(x, u, w, jparams({**model.params, "semi_major_axis": 353e3}), 2.0)
    given = model.step(
        x, u, w, jparams({**model.params, "semi_major_axis": 6.731e6, "mean_motion": N_PAPER}), 2.0
    )
    np.testing.assert_allclose(np.asarray(given), np.asarray(derived), rtol=1e-12, atol=1e-12)
    leo = model.step(x, u, w, jparams({**model.params, "semi_major_axis": 6.731e6}), 2.0)
    assert not np.allclose(np.asarray(leo), np.asarray(given), rtol=1e-9, atol=0)


def test_cw_paper_mean_motion_value():
    assert abs(N_PAPER - 0.0952) < 5e-4


# ------------------------------------------------------------------------------ 5. linear


@by_linear_model
def test_linear_matrices_reproduce_step(model: Model):
    n, m, nw = len(model.states), len(model.inputs), len(model.disturbances)
    s = scales(model)
    for point in param_points(model):
        params = jparams(point)
        A, B, E = (np.asarray(M) for M in model.linear(params, s.dt))
        assert A.shape == (n, n) and B.shape == (n, m) and E.shape == (n, nw)
        X, U, W = random_point(model, rng_for(model, f"linear/{point}"), batch=(5,))
        step = model.discretize(params, s.dt)
        for x, u, w in zip(X, U, W):
            got = np.asarray(step(x, u, w))
            lin = A @ np.asarray(x) + B @ np.asarray(u) + E @ np.asarray(w)
            np.testing.assert_allclose(
                got,
                lin,
                rtol=1e-12,
                atol=1e-13 * (np.abs(lin).max() + 1),
                err_msg=f"{model.id} at {point}",
            )
