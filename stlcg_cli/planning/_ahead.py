"""The planner's use of a second core, kept apart from the algorithm: the optimiser and the
adversary compile side by side, round 1 runs beside the search's gate, and a round's first
retry beside its full step. Each speculation computes what the serial planner would, so the
plans are the same with one core or two (``spare_core``)."""

from __future__ import annotations

import os
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import jax
import numpy as np

from ..jaxsetup import loop_options, put
from ..lowerings import compile_kept, mission_identity
from ..mission.spaces import Theta
from ..problem import (
    Falsifier,
    FalsifySettings,
    Problem,
    SteppedOptimizerFn,
    ThetaResult,
    kept,
    make_theta_optimizer,
)
from ..search import Start, search_start
from ._run import Run

#: The step scales a round retries at, in turn, while its optimisation has not improved on
#: its start by more than ``RETRY_GAIN`` of the start's loss (1 is the learning rate as given).
RETRY_STEPS = (0.2, 0.04)
RETRY_GAIN = 1e-3


@dataclass
class Started:
    """What the start of a run leaves for its rounds."""

    stepped: SteppedOptimizerFn  # the compiled optimiser (theta, examples, mask, step scale)
    falsifier: Falsifier
    begin: Start  # the search's choice of a starting design
    first: ThetaResult | None  # round 1's optimisation, if it is done already
    compile_seconds: float
    search_seconds: float
    full_step: jax.Array  # the step scale 1 (the learning rate as given), on the device

    def optimizer(self, begin: Theta, examples: jax.Array, mask: jax.Array) -> ThetaResult:
        """The optimiser at the full step (what the search calls)."""
        return self.stepped(begin, examples, mask, self.full_step)


def start(run: Run) -> Started:
    """Compile the optimiser (and, on the spare core, the adversary), then search for the
    starting design, with round 1 from the initial design running beside the search's gate."""
    settings, problem, theta = run.settings, run.problem, run.theta
    compile_start = time.perf_counter()
    examples0, mask0 = run.examples.on_device(run.dtype)
    full_step = put(1.0, run.dtype)
    key = ("optimizer", settings.inner_iterations, settings.learning_rate, settings.objective,
           settings.temperature, run.examples.capacity, str(run.dtype))

    def build_optimizer() -> SteppedOptimizerFn:
        jitted = make_theta_optimizer(problem, iterations=settings.inner_iterations,
                                      learning_rate=settings.learning_rate,
                                      objective=settings.objective,
                                      temperature=settings.temperature)
        identity = mission_identity(run.mission, "optimizer", settings.smoothing,
                                    settings.constraint_weight, key)
        compiled: SteppedOptimizerFn = compile_kept(jitted, (theta, examples0, mask0, full_step),
                                                    identity, loop_options())
        return compiled

    with ThreadPoolExecutor(2) as pool:
        # The falsifier compiles on the spare core while the optimiser compiles here (XLA
        # releases the GIL; cold, these are the two longest compiles of a plan), and goes on
        # compiling while the search and round 1 run: the first falsifier call comes after
        # round 1's optimisation.
        building = (pool.submit(falsifier_for, problem, settings.falsify_settings(), theta)
                    if spare_core() else None)
        stepped = kept(problem, key, build_optimizer)  # once per process (``programs``)

        def optimizer(begin: Theta, examples: jax.Array, mask: jax.Array) -> ThetaResult:
            return stepped(begin, examples, mask, full_step)

        compile_seconds = time.perf_counter() - compile_start
        search_begin = time.perf_counter()
        # Round 1 from the initial design, on the spare core while the search's gate runs:
        # used if the search keeps the initial design (it computes the same thing). The gate
        # holds the other core, so no retry runs ahead (the first round's start is the
        # initial design, which its full step improves on: on mission 1, 11.8 -> 1.5).
        ahead = (pool.submit(optimise_round, stepped, theta, examples0, mask0,
                             speculate=False) if spare_core() else None)
        begin = search_start(problem, settings.search_settings(), theta, examples0, mask0,
                             optimizer, run.seed)
        first = begin.result
        if first is None and begin.theta is theta and ahead is not None:
            first = ahead.result()
        search_seconds = time.perf_counter() - search_begin
        waiting = time.perf_counter()
        falsifier = (building.result() if building is not None
                     else falsifier_for(problem, settings.falsify_settings(), theta))
        compile_seconds += time.perf_counter() - waiting
    return Started(stepped, falsifier, begin, first, compile_seconds, search_seconds,
                   full_step)


def optimise_round(stepped: SteppedOptimizerFn, theta: Theta, examples: jax.Array,
                   mask: jax.Array, *, speculate: bool = True) -> ThetaResult:
    """A round's optimisation from ``theta``: the compiled optimiser at the full step, and, if
    that did not lower the example loss, again at the smaller steps of ``RETRY_STEPS`` (the
    lowest loss kept). ``speculate``: run the first retry on the spare core beside the full
    step (False where that core is taken).

    A warm start is why: a fresh Adam's first steps are about the learning rate in every
    coordinate, which throws a converged design out of its basin; on mission 1 the late
    rounds then ended where they began (the best iterate was the start itself), and 3 of 50
    seeds ran out of rounds a few hundredths short of robust. A fifth of the step improved
    all three (the paper's L-BFGS-B has a line search for the same reason).
    """
    def at(scale: float) -> ThetaResult:
        return stepped(theta, examples, mask, put(scale, examples.dtype))

    with ThreadPoolExecutor(1) as pool:
        # the first retry runs on the spare core beside the full step (it is used only if
        # the full step did not improve; the choice is the same as running them in turn)
        first_retry = pool.submit(at, RETRY_STEPS[0]) if speculate and spare_core() else None
        result = at(1.0)
        start_loss = float(np.asarray(result.losses)[0])  # the first iterate is theta itself
        for i, scale in enumerate(RETRY_STEPS):
            if not start_loss - float(result.loss) <= RETRY_GAIN * abs(start_loss):
                break
            again = first_retry.result() if i == 0 and first_retry is not None else at(scale)
            if float(again.loss) < float(result.loss):
                result = again
    return result


def spare_core() -> bool:
    """Whether this process may use a second CPU core for work it might not need."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        cores = os.cpu_count() or 1
    return cores >= 2


def falsifier_for(problem: Problem, settings: FalsifySettings, theta: Theta) -> Falsifier:
    """The compiled adversary for ``problem`` and ``settings`` (kept for the process: the
    planner's rounds and a judge with the same settings share it)."""
    dtype = str(next(iter(theta.values())).dtype)

    def build() -> Falsifier:
        falsifier = Falsifier(problem, settings)
        falsifier.warm_up(theta, mission_identity(
            problem.mission, "falsifier", problem.smoothing, problem.constraint_weight,
            settings, dtype))
        return falsifier

    return kept(problem, ("falsifier", settings, dtype), build)
