"""The global search's record: each candidate's score, the mixed-integer seed's report, the
``SearchReport`` for the plan file and the CLI, and the ``Start`` handed to the planner."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ..mission.spaces import Theta
from ..problem import ThetaResult, UpperBound


@dataclass(frozen=True)
class StartScore:
    """One candidate start after optimisation: its exact robustness, worst over the examples."""

    index: int
    kind: str  # local | init | random | constant | near | mip
    rho: float


@dataclass(frozen=True)
class MipSeedReport:
    """What the mixed-integer seed did (or why it did not run)."""

    ran: bool
    status: str  # the solver's status, or "skipped"
    note: str
    seconds: float
    rho: float  # exact robustness of the MILP's own plan, worst over the examples


@dataclass(frozen=True)
class SearchReport:
    """The global search's record, for the plan file and the CLI."""

    mode: str
    ran: bool  # whether the multi-start batch ran
    reason: str
    examples: int
    smoothing: list[float]  # the continuation's k, stage by stage
    iterations: int  # per stage
    scores: list[StartScore]
    winner: int  # index into scores
    mip: MipSeedReport | None
    seconds: float
    #: the gate: exact robustness at the nominal chi of the initial design's local optimum for
    #: the nominal chi alone (nan when the search is off)
    gate_rho: float = math.nan
    #: the upper bound the search proved while its MIP seed ran (None: none was computed)
    bound: UpperBound | None = None

    @property
    def best(self) -> StartScore:
        return self.scores[self.winner]

    def as_dict(self) -> dict[str, Any]:
        from ..io import finite_or_none

        best = self.best
        return {
            "mode": self.mode,
            "ran": self.ran,
            "reason": self.reason,
            "examples": self.examples,
            "smoothing": self.smoothing,
            "iterations": self.iterations,
            "winner": {"index": best.index, "kind": best.kind,
                       "rho_exact": finite_or_none(best.rho)},
            "starts": [{"index": s.index, "kind": s.kind, "rho_exact": finite_or_none(s.rho)}
                       for s in self.scores],
            "mip": None if self.mip is None else {**asdict(self.mip),
                                                  "rho": finite_or_none(self.mip.rho)},
            "seconds": self.seconds,
            "gate_rho_nominal": finite_or_none(self.gate_rho),
        }

    def summary(self) -> str:
        """One line for the CLI."""
        best = self.best
        if not self.ran and self.mip is None:
            return f"search ({self.mode}): {self.reason}"
        if self.mode == "auto" and self.winner == 0:
            return (f"search ({self.mode}): no start of {len(self.scores)} beat the initial "
                    f"design's local optimum ({best.rho:.6g} on {self.examples} examples), so "
                    f"the planner starts from the initial design; {self.seconds:.1f} s")
        return (f"search ({self.mode}): start {best.index} ({best.kind}) won with exact "
                f"robustness {best.rho:.6g} on {self.examples} examples, of {len(self.scores)} "
                f"starts (the initial design's local optimum: {self.scores[0].rho:.6g}); "
                f"{self.seconds:.1f} s")


@dataclass(frozen=True)
class Start:
    """The design the planner starts from; ``result`` is the planner optimiser's own result on
    the same examples when the winner came from it (so the first round need not repeat it)."""

    theta: Theta
    result: ThetaResult | None
    report: SearchReport


def finite_or_minus_inf(value: object) -> float:
    """A score as a float, NaN counted as -inf (a failed candidate never wins)."""
    v = float(np.asarray(value))
    return -math.inf if math.isnan(v) else v
