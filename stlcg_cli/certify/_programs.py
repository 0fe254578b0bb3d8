"""The certifier's compiled programs, one set per mission (not per plan), kept for reuse.

A mission's bounds (per engine), its exact robustness and its falsifier all take theta (or
the affine fit) as an argument, so the plans of one mission (a benchmark's seeds, verify
--certify after plan) share one compilation. The last few missions' programs are kept,
keyed by the mission's text.
"""

from __future__ import annotations

from collections.abc import Callable

import jax
import jax.numpy as jnp

from ..mission.model import Mission
from ..mission.spaces import Theta
from ..problem import Falsifier, FalsifySettings, make_problem
from . import _compiling as compiling
from ._boxbounds import BoxBounder, EngineData, box_centre_radius

#: The batched bounding program: (data, theta, lo, hi, target) -> (lower, scores, rho_c).
BatchedFn = Callable[..., tuple[jax.Array, jax.Array, jax.Array]]


class Program:
    """Everything compiled for one mission (not one plan): the bounds per engine, the exact
    robustness and the falsifier, all taking theta (or the affine fit) as an argument."""

    def __init__(self, mission: Mission, smoothing: float) -> None:
        self.bounder = BoxBounder(mission)
        self.problem = make_problem(mission, smoothing)
        self.exact = compiling.jit(jax.vmap(self.problem.values_exact, in_axes=(None, 0)))
        self._batched: dict[str, BatchedFn] = {}
        self._falsifier: Falsifier | None = None

    def batched(self, engine: str) -> BatchedFn:
        """(data, theta, lo (B, d), hi (B, d), target) -> lower bounds, split scores and the
        exact value at the centres of target 0 (the spec) or j >= 1 (constraint j - 1)."""
        if engine not in self._batched:
            bounder, problem = self.bounder, self.problem

            def one(
                data: EngineData, theta: Theta, lo: jax.Array, hi: jax.Array, target: jax.Array
            ) -> tuple[jax.Array, jax.Array, jax.Array]:
                centre, radius = box_centre_radius(lo, hi)
                value, score = bounder.lower_and_split_scores(engine, data, centre, radius,
                                                              target)
                rho_c = problem.values_exact(theta, centre)[target]
                return value, score, jnp.where(jnp.isnan(rho_c), -jnp.inf, rho_c)

            self._batched[engine] = compiling.jit(jax.vmap(one, in_axes=(None, None, 0, 0, None)))
        return self._batched[engine]

    def falsifier(self) -> Falsifier:
        if self._falsifier is None:
            self._falsifier = Falsifier(self.problem, FalsifySettings())
        return self._falsifier


#: Compiled programs of recently certified missions, keyed by their text (plans of one mission,
#: e.g. a benchmark's seeds, share one compilation).
_PROGRAMS: dict[tuple[object, float], tuple[Mission, Program]] = {}
_KEEP = 4


def mission_program(mission: Mission, smoothing: float) -> Program:
    """The mission's programs: compiled on first use, then kept for the last few missions."""
    key = (mission.text, float(smoothing)) if mission.text else (
        id(mission), float(smoothing))
    hit = _PROGRAMS.get(key)
    if hit is not None:
        return hit[1]
    program = Program(mission, smoothing)
    if len(_PROGRAMS) >= _KEEP:
        _PROGRAMS.pop(next(iter(_PROGRAMS)))
    _PROGRAMS[key] = (mission, program)
    return program
