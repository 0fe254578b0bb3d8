"""Design (theta) and exogenous (chi) parameter spaces of a mission.

theta is a dict of named arrays (a pytree); chi is one flat vector whose layout is: the
exogenous initial-state components, then the exogenous model parameters, then the
disturbance, T x n_w numbers in time-major order. Each has box bounds.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from ..errors import SpecError, did_you_mean
from .model import Mission, knot_count

Theta = dict[str, jax.Array]


def theta_arrays(theta: Mapping[str, object]) -> Theta:
    """A design as float64 JAX arrays (from a plan file's lists, NumPy arrays or scalars)."""
    return {k: jnp.asarray(v, jnp.float64) for k, v in theta.items()}


@dataclass(frozen=True)
class DesignSpace:
    """Shapes, initial value and box bounds of theta."""

    kind: str
    knots: int
    init: dict[str, np.ndarray]
    lower: dict[str, np.ndarray]
    upper: dict[str, np.ndarray]

    @property
    def size(self) -> int:
        return int(sum(v.size for v in self.init.values()))


def design_space(mission: Mission) -> DesignSpace:
    """theta's arrays for the mission's design kind, with their initial values and boxes."""
    d = mission.design
    n, m = len(mission.model.states), len(mission.model.inputs)
    knots = knot_count(mission.steps, d.knot_every, d.interpolation)
    if d.kind == "tracking":
        shapes = {"K": (m, n), "u_ref": (knots, m), "x_ref": (knots, n)}
        lo, hi = d.bounds if d.bounds is not None else (-np.inf, np.inf)
        init = {k: np.broadcast_to(np.asarray(d.init.get(k, 0.0), float), s).copy()
                for k, s in shapes.items()}
        lower = {k: np.full(s, lo) for k, s in shapes.items()}
        upper = {k: np.full(s, hi) for k, s in shapes.items()}
        for k, (entry_lo, entry_hi) in d.entry_bounds.items():
            lower[k] = np.broadcast_to(np.asarray(entry_lo, float), shapes[k]).copy()
            upper[k] = np.broadcast_to(np.asarray(entry_hi, float), shapes[k]).copy()
    else:
        bounds = np.array([d.input_bounds[name] for name in mission.model.inputs], float)
        lower = {"u": np.broadcast_to(bounds[:, 0], (knots, m)).copy()}
        upper = {"u": np.broadcast_to(bounds[:, 1], (knots, m)).copy()}
        centre = 0.5 * (bounds[:, 0] + bounds[:, 1])
        init = {"u": np.broadcast_to(np.asarray(d.init.get("u", centre), float),
                                     (knots, m)).copy()}
    return DesignSpace(d.kind, knots, init, lower, upper)


@dataclass(frozen=True)
class ExogenousSpace:
    """The flat chi vector: component names, boxes and nominal values."""

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    nominal: np.ndarray
    state_index: tuple[int, ...]  # for each exogenous initial-state component, its state index
    param_names: tuple[str, ...]
    disturbance_index: tuple[int, ...]  # disturbance channels in chi (model order)
    steps: int

    @property
    def size(self) -> int:
        return len(self.names)

    def components(self) -> list[str]:
        """User-facing component names: disturbance channels once, not once per step."""
        head = len(self.state_index) + len(self.param_names)
        channels = [self.names[head + i].split("[")[0] for i in range(len(self.disturbance_index))]
        return [*self.names[:head], *channels]


def exogenous_space(mission: Mission) -> ExogenousSpace:
    """The chi layout of a mission (see the module docstring)."""
    model = mission.model
    ex = mission.exogenous
    names: list[str] = []
    lo: list[float] = []
    hi: list[float] = []
    nom: list[float] = []
    state_index = []
    for name, box in ex.initial_state.items():
        state_index.append(model.states.index(name))
        names.append(name)
        lo.append(box.lo)
        hi.append(box.hi)
        nom.append(box.nominal)
    for name, box in ex.params.items():
        names.append(name)
        lo.append(box.lo)
        hi.append(box.hi)
        nom.append(box.nominal)
    channels = [c for c in model.disturbances if c in ex.disturbance]
    for k in range(mission.steps if channels else 0):
        for c in channels:
            box = ex.disturbance[c]
            names.append(f"{c}[{k}]")
            lo.append(box.lo)
            hi.append(box.hi)
            nom.append(box.nominal)
    return ExogenousSpace(
        names=tuple(names),
        lower=np.asarray(lo, float),
        upper=np.asarray(hi, float),
        nominal=np.asarray(nom, float),
        state_index=tuple(state_index),
        param_names=tuple(ex.params),
        disturbance_index=tuple(model.disturbances.index(c) for c in channels),
        steps=mission.steps,
    )


def split_chi(
    mission: Mission, space: ExogenousSpace, chi: jax.Array
) -> tuple[jax.Array, dict[str, jax.Array], jax.Array]:
    """(x0, params, disturbance (T, n_w)) from a flat chi vector, differentiably."""
    model = mission.model
    dtype = chi.dtype
    x0 = jnp.asarray([mission.initial_state[s] for s in model.states], dtype)
    n_state = len(space.state_index)
    if n_state:
        x0 = x0.at[jnp.asarray(space.state_index)].set(chi[:n_state])
    params = {k: jnp.asarray(v, dtype) for k, v in mission.params.items()}
    for i, name in enumerate(space.param_names):
        params[name] = chi[n_state + i]
    head = n_state + len(space.param_names)
    w = jnp.zeros((mission.steps, len(model.disturbances)), dtype)
    if space.disturbance_index:
        block = chi[head:].reshape(mission.steps, len(space.disturbance_index))
        w = w.at[:, jnp.asarray(space.disturbance_index)].set(block)
    return x0, params, w


def chi_from_values(
    space: ExogenousSpace,
    values: dict[str, object],
    *,
    allow_outside: bool = False,
    where: str = "",
) -> np.ndarray:
    """A flat chi from named values (missing ones nominal).

    Keys are initial-state components, parameters or disturbance channels; a disturbance value
    is one number (every step) or a list of T numbers. Values must lie in their boxes unless
    ``allow_outside``.
    """
    chi = space.nominal.copy()
    head = len(space.state_index) + len(space.param_names)
    scalars = {name: i for i, name in enumerate(space.names[:head])}
    channels = {name: j for j, name in enumerate(space.components()[head:])}
    prefix = f"{where}: " if where else ""
    for key, value in values.items():
        if key in scalars:
            idx = [scalars[key]]
            vals = np.asarray([_number(value, key, prefix)])
        elif key in channels:
            n_ch = len(channels)
            idx = [head + k * n_ch + channels[key] for k in range(space.steps)]
            if not isinstance(value, (list, tuple, np.ndarray)):
                vals = np.full(space.steps, _number(value, key, prefix))
            elif len(value) == space.steps:
                vals = np.asarray([_number(v, f"{key}[{k}]", prefix)
                                   for k, v in enumerate(value)])
            else:
                raise SpecError(f"{prefix}disturbance '{key}' needs one number or a list of "
                                f"{space.steps} numbers, got a list of {len(value)}")
        else:
            known = [*scalars, *channels]
            raise SpecError(f"{prefix}'{key}' is not an exogenous parameter of this mission"
                            f"{did_you_mean(key, known)}; known: {', '.join(known) or 'none'}")
        chi[idx] = vals
        lo, hi = space.lower[idx], space.upper[idx]
        outside = (vals < lo - 1e-12) | (vals > hi + 1e-12)
        if outside.any() and not allow_outside:
            raise SpecError(f"{prefix}{key} = {vals[outside][0]:g} is outside its box "
                            f"[{lo[outside][0]:g}, {hi[outside][0]:g}] (pass --allow-outside "
                            "to simulate it anyway)")
    return chi


def _number(value: object, key: str, prefix: str) -> float:
    """A finite number (a number, or text such as '0.5' from the command line)."""
    from ..limits import clip_quote

    shown = clip_quote(repr(value))
    if isinstance(value, bool):
        raise SpecError(f"{prefix}value of '{key}' must be a number, got {shown}")
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        raise SpecError(f"{prefix}value of '{key}' must be a number, got {shown}") from None
    if not math.isfinite(number):
        raise SpecError(f"{prefix}value of '{key}' must be a finite number, got {shown}")
    return number
