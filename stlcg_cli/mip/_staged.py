"""The mixed-integer global step at any horizon: a robust MILP solved coarse, then in a tube.

A MILP over every step of a long horizon has binaries in proportion to the steps, and HiGHS's
time to a good plan grows much faster than that (narrow passage's nominal optimum, 0.40: 2 s
at T = 25, 18 s at T = 50, 85 s at T = 75, 110 s at T = 100 on this project's 2-core CPU).
Its dual bound is tight from the start; what takes the time is finding the plan. So:

1. **Coarse.** The spec is encoded over every c-th sample only (c chosen so that about
   ``COARSE_SAMPLES`` samples remain, and dividing every bounded interval), the inputs are held
   over blocks of c steps, and the dynamics and hard constraints stay exact at every step. A
   problem of the size the MILP solves in seconds.
2. **Tube.** The full-resolution MILP, started from the coarse plan (a MIP start) and
   restricted to a tube around its trajectory (every state within ``TUBE_FRACTION`` of its
   range): where the tube keeps a region's faces apart, their max needs no binary, so the
   program is small. It repairs what the coarse plan does between its samples (cutting an
   obstacle's corner). Repeated around each new plan while it improves (a local search in
   the space of plans, each step exact inside its tube).

With ``robust`` (linear closed loops in which chi enters affinely: initial states and
disturbances), every affine term of the spec is encoded at its worst case over the exogenous
box, so a plan whose MILP value is positive satisfies the spec's surrogate, hence the spec, at
every chi of the box (region tests keep their sign under the surrogates). The planner's
optimiser then polishes the plan and the falsifier judges it, as for every seed.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..mission.model import Mission
from ..stl import ast
from ..stl.analysis import interval_steps
from ._build import MipPlan, solve_mip
from ._predicates import NotEncodableError

#: Samples of the coarse stage's spec: the size of stlpy's own examples (T = 15 to 25), which
#: the seed's MILP solves in seconds.
COARSE_SAMPLES = 25
#: The tube's half-width around the previous plan's trajectory, as a fraction of each state's
#: range over the problem.
TUBE_FRACTION = 0.2
#: Tube solves at most, after the coarse one.
TUBE_ROUNDS = 4
#: An improvement smaller than this ends the tube's search.
TUBE_GAIN = 1e-4
#: Each MILP's limit is in CPU seconds of HiGHS's thread, so a machine shared with other work
#: gets the same search as a quiet one (a limit in seconds of the wall clock had the door
#: puzzle's seed reach 0.35 on a quiet machine and -0.15 on a loaded one); the wall clock
#: is capped at this multiple of it.
WALL_CAP = 3.0


@dataclass(frozen=True)
class Stage:
    """One MILP of the staged solve."""

    stage: str  # coarse | tube | full
    coarsen: int
    status: str
    claimed: float  # the MILP's value of its plan (-inf without one)
    binary: int
    seconds: float  # build and solve


@dataclass(frozen=True)
class StagedPlan:
    """The staged solve's best full-resolution plan (None if no stage found one)."""

    theta: dict[str, np.ndarray] | None
    claimed: float  # its value at full resolution, in the encoding's terms (-inf without one)
    robust: bool  # the encoding was the worst case over the exogenous box
    stages: tuple[Stage, ...]
    seconds: float
    why_nominal: str = ""  # why the robust encoding was not used, when it was not

    def summary(self) -> str:
        """One line for the plan's notes."""
        kind = "robust (worst case over the box)" if self.robust else "nominal"
        parts = [f"{s.stage} {s.status} {s.claimed:.4g} ({s.binary} binaries, "
                 f"{s.seconds:.1f} s)" for s in self.stages]
        text = f"{kind} MILP: " + "; ".join(parts)
        if self.why_nominal:
            text += f"; not robust because {self.why_nominal}"
        return text


def coarsening(mission: Mission, target: int = COARSE_SAMPLES) -> int:
    """How many steps one coarse sample stands for: about steps / ``target``, a divisor of
    every bounded interval's bounds (in steps) so that the spec means the same on the
    coarse samples; 1 (no coarsening) for short horizons."""
    steps = mission.steps
    wanted = max(1, round(steps / max(1, target)))
    if wanted == 1:
        return 1
    common = 0
    for node in _walk(mission.spec):
        interval = getattr(node, "interval", None)
        if interval is None:
            continue
        span = interval_steps(interval, mission.dt, text=mission.spec_text)
        for bound in (span.lo, span.hi):
            if bound is not None and 0 < bound < steps:
                common = math.gcd(common, bound)
    if common == 0:
        return wanted
    divisors = [d for d in range(1, common + 1) if common % d == 0]
    return min(divisors, key=lambda d: (abs(d - wanted), d))


def solve_staged(
    mission: Mission,
    chi: np.ndarray,
    *,
    time_limit: float,
    facets: int = 16,
    seed: int = 0,
    relative_gap: float = 0.05,
    constraint_slack: float | np.ndarray = 1e-5,
    robust: bool = True,
) -> StagedPlan:
    """The best plan the coarse and tube stages find for ``chi`` (the nominal), each MILP
    within ``time_limit`` CPU seconds of HiGHS's search (the tube's within a third of it;
    the wall clock at most ``WALL_CAP`` times that). Region tests are encoded by
    their affine surrogates; quadratic costs are left to the optimiser that polishes the
    plan. SpecError if the mission is not encodable at all."""
    start = time.perf_counter()
    why = ""
    if robust and mission.exogenous.params:
        robust, why = False, "model parameters are uncertain (not affine in the closed loop)"
    c = coarsening(mission)
    stages: list[Stage] = []

    def solve(stage: str, limit: float, coarsen: int = 1,
              around: Mapping[str, np.ndarray] | None = None) -> MipPlan:
        nonlocal robust, why
        t0 = time.perf_counter()
        tube = None if around is None else (around, TUBE_FRACTION)
        try:
            plan = solve_mip(mission, chi[None], time_limit=WALL_CAP * limit, cpu_limit=limit,
                             facets=facets, seed=seed,
                             relative_gap=relative_gap, ignore_quadratic=True, surrogates=True,
                             constraint_slack=constraint_slack, robust=robust, coarsen=coarsen,
                             start=around, tube=tube)
        except NotEncodableError:
            if not robust:
                raise
            # a norm under the box (a ball, norm() in the spec): plan for the nominal chi
            robust, why = False, ("a predicate takes a norm (a ball, or norm() in the spec), "
                                  "whose worst case over the box is not affine")
            return solve(stage, limit, coarsen, around)
        value = plan.report.claimed_rho if plan.report.has_solution else -math.inf
        stages.append(Stage(stage, coarsen, plan.report.status, value, plan.report.binary,
                            time.perf_counter() - t0))
        return plan

    first = solve("coarse" if c > 1 else "full", time_limit, coarsen=c)
    best: dict[str, np.ndarray] | None = None
    best_value = -math.inf
    if c == 1 and first.report.has_solution:
        best, best_value = first.theta, stages[-1].claimed
        if first.report.status == "optimal":
            return StagedPlan(best, best_value, robust, tuple(stages),
                              time.perf_counter() - start, why)
    current = first.theta if first.report.has_solution else None
    for _ in range(TUBE_ROUNDS):
        if current is None:
            break
        refined = solve("tube", time_limit / 3, around=current)
        value = stages[-1].claimed
        if not refined.report.has_solution or value <= best_value + TUBE_GAIN:
            break
        best, best_value = refined.theta, value
        current = refined.theta
    return StagedPlan(best, best_value, robust, tuple(stages), time.perf_counter() - start, why)


def _walk(node: ast.Formula) -> list[ast.Formula]:
    out = [node]
    for child in ast.children(node):
        out.extend(_walk(child))
    return out
