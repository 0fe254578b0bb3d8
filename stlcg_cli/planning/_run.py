"""What one planning run carries through its phases: the problem, the random generator, the
examples (a buffer of static shape, so the compiled optimiser never retraces) and the notes."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import jax
import jax.numpy as jnp
import numpy as np

from ..jaxsetup import put
from ..mission.model import Mission
from ..mission.simulate import initial_theta
from ..mission.spaces import Theta
from ..problem import Problem, kept, make_problem, sample_uniform
from ._constraints import check_initial_feasibility
from ._settings import PlannerSettings


@dataclass
class Examples:
    """The chi examples so far: the first ``count`` rows of a buffer of fixed capacity."""

    buffer: np.ndarray  # (capacity, d)
    count: int
    counterexample: np.ndarray  # (capacity,) which rows came from the adversary

    @classmethod
    def first(cls, rows: np.ndarray, capacity: int, size: int) -> Examples:
        buffer = np.zeros((capacity, size))
        buffer[: len(rows)] = rows
        return cls(buffer, len(rows), np.zeros(capacity, bool))

    @property
    def capacity(self) -> int:
        return self.buffer.shape[0]

    def add(self, chi: np.ndarray) -> None:
        """A counterexample, if there is room (there always is within max_rounds)."""
        if self.count < self.capacity:
            self.buffer[self.count] = chi
            self.counterexample[self.count] = True
            self.count += 1

    def on_device(self, dtype: jnp.dtype) -> tuple[jax.Array, jax.Array]:
        """(the buffer, the mask of the rows in use) as device arrays."""
        return put(self.buffer, dtype), put(np.arange(self.capacity) < self.count)


@dataclass
class Run:
    """One planning run's context."""

    mission: Mission
    settings: PlannerSettings
    seed: int
    rng: np.random.Generator
    problem: Problem
    dtype: jnp.dtype
    theta: Theta  # the initial design
    examples: Examples
    rounds: int  # rounds at most
    single: bool  # one round optimised to convergence (dr, nominal, or no chi at all)
    started: float = field(default_factory=time.perf_counter)
    notes: list[str] = field(default_factory=list)


def new_run(mission: Mission, settings: PlannerSettings, seed: int) -> Run:
    """The context of a run of cg, dr or nominal: the problem, the initial design and the
    first examples (cg: ``initial_examples`` drawn uniformly; dr: ``dr_examples``; nominal,
    or a mission without exogenous parameters: the nominal chi alone)."""
    started = time.perf_counter()
    check_initial_feasibility(mission)
    rng = np.random.default_rng(seed)
    problem = problem_for(mission, settings)
    space = problem.chi
    dtype = jnp.float64 if jax.config.read("jax_enable_x64") else jnp.float32
    theta = initial_theta(mission, dtype)
    if space.size == 0:
        first, capacity, rounds = space.nominal[None], 1, 1
    elif settings.method == "cg":
        first = sample_uniform(space, rng, settings.initial_examples)
        capacity = settings.initial_examples + settings.max_rounds * settings.counterexamples
        rounds = settings.max_rounds
    elif settings.method == "dr":
        first = sample_uniform(space, rng, settings.dr_examples)
        capacity, rounds = settings.dr_examples, 1
    else:
        first, capacity, rounds = space.nominal[None], 1, 1
    # Without exogenous parameters there is one chi (of size 0): plan it as the nominal
    # method does, whatever the method asked for.
    single = settings.method != "cg" or space.size == 0
    return Run(mission, settings, seed, rng, problem, dtype, theta,
               Examples.first(first, capacity, space.size), rounds, single, started)


def problem_for(mission: Mission, settings: PlannerSettings) -> Problem:
    """The mission's problem at the settings' smoothing and constraint weight (kept for the
    process, with the programs compiled from it)."""
    return kept(mission, ("problem", settings.smoothing, settings.constraint_weight),
                lambda: make_problem(mission, settings.smoothing,
                                     constraint_weight=settings.constraint_weight))
