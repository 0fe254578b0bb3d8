"""What a certification returns: the verdicts, and the certificate of the spec and of each
hard constraint (bounds on the minimum over the whole chi box, and where they were found)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..verdicts import Verdict
from ._boxbounds import Limiting

CERTIFIED = Verdict.CERTIFIED
VIOLATED = Verdict.VIOLATED
INCONCLUSIVE = Verdict.INCONCLUSIVE


@dataclass(frozen=True)
class ConstraintBound:
    """The certificate of one hard constraint: bounds on the minimum of its margin over the
    whole chi box. ``certified`` when lower >= 0 (the constraint holds for every chi),
    ``violated`` when upper < 0 (it fails at ``upper_chi``)."""

    name: str
    verdict: Verdict
    lower: float
    upper: float
    upper_chi: np.ndarray
    boxes: int
    seconds: float
    stop: str


@dataclass(frozen=True)
class CertifyResult:
    """The outcome of ``certify_plan``.

    ``lower`` is a sound lower bound on min over the chi box of the exact robustness,
    ``upper`` the lowest exact robustness found (attained at ``upper_chi``). ``verdict`` is
    the plan's: certified only if the spec and every hard constraint are; violated if either
    is; ``spec_verdict`` is the spec's alone and ``constraints`` each constraint's.
    """

    verdict: Verdict  # certified | violated | inconclusive
    lower: float
    upper: float
    boxes: int  # boxes bounded (the root included)
    seconds: float
    stop: str  # certified | violated | tolerance | max-boxes | time-limit | exhausted
    method: str  # affine | interval
    worst_lo: np.ndarray  # the box holding the worst lower bound
    worst_hi: np.ndarray
    upper_chi: np.ndarray
    limiting: Limiting
    names: tuple[str, ...]  # chi component names
    spec_verdict: Verdict | None = None  # None: not recorded (then ``verdict`` is the spec's)
    constraints: tuple[ConstraintBound, ...] = ()

    @property
    def gap(self) -> float:
        return self.upper - self.lower

    @property
    def counterexample(self) -> np.ndarray | None:
        """A chi that breaks the plan, when the verdict is ``violated``: the spec's, else the
        chi of a violated constraint."""
        if self.verdict != VIOLATED:
            return None
        if self.spec_verdict in (None, VIOLATED):
            return self.upper_chi
        return next(c.upper_chi for c in self.constraints if c.verdict == VIOLATED)


def bounds_verdict(lower: float, upper: float, strict: bool = True) -> Verdict | None:
    """The verdict that bounds on a minimum decide, None while they decide nothing: the spec
    (strict) holds when its robustness is > 0, a constraint when its margin is >= 0."""
    if lower > 0 or (not strict and lower >= 0):
        return CERTIFIED
    if upper < 0:
        return VIOLATED
    return None


def combine_verdicts(verdicts: list[Verdict]) -> Verdict:
    """certified if all are, violated if any is, else inconclusive."""
    if any(v == VIOLATED for v in verdicts):
        return VIOLATED
    if all(v == CERTIFIED for v in verdicts):
        return CERTIFIED
    return INCONCLUSIVE
