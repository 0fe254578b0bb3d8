"""What a planning run returns: one ``Round`` per round of the loop, and the ``PlanResult``."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..mip import MipReport
from ..mission.model import Mission
from ..problem import FalsifyResult, UpperBound
from ..search import SearchReport
from ..verdicts import PlanStatus
from ._settings import PlannerSettings


@dataclass
class Round:
    """What one round of the loop did."""

    round: int
    objective: float
    worst_chi: np.ndarray
    worst_rho: float
    worst_rho_smooth: float
    examples: int
    seconds: float
    worst_margin: float = math.inf  # the lowest hard-constraint margin found (inf: none)


@dataclass
class PlanResult:
    """The outcome of a planning run (serialised by ``planfile``)."""

    mission: Mission
    settings: PlannerSettings
    seed: int
    theta: dict[str, np.ndarray]
    examples: np.ndarray
    counterexample: np.ndarray  # bool per example
    history: list[Round]
    worst: FalsifyResult
    worst_formulas: np.ndarray
    effort_nominal: float
    rho_nominal: float
    compile_seconds: float
    optimise_seconds: float
    total_seconds: float
    status: PlanStatus  # robust (the worst case satisfies the spec) | not-robust |
    #                   infeasible (bound proves no plan exists) | failed
    notes: list[str] = field(default_factory=list)
    mip: MipReport | None = None  # the mixed-integer solve, for method mip
    #: The cost terms at the nominal chi: effort (N s), and the weighted effort, state, input,
    #: terminal and total cost (see ``cost_terms``).
    cost: dict[str, float] = field(default_factory=dict)
    search: SearchReport | None = None  # the global search for the starting design
    #: the best proven upper bound on the worst-case robustness any design reaches
    bound: UpperBound | None = None

    @property
    def succeeded(self) -> bool:
        return self.status == PlanStatus.ROBUST


ProgressFn = Callable[[Round], None]
