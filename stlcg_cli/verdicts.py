"""The answers the library gives, as enumerations that callers branch on.

Both are ``str`` enumerations whose values are the words the JSON reports have always used,
so ``json.dumps`` writes them unchanged and ``Verdict.CERTIFIED == "certified"`` holds. The
CLI maps them to exit codes in one place (``stlcg_cli/cli/exits.py``).
"""

from __future__ import annotations

from enum import Enum


class _Word(str, Enum):
    """A str enumeration that prints (``str()``, f-strings) as its value."""

    def __str__(self) -> str:
        return str(self.value)

    def __format__(self, spec: str) -> str:
        return format(str(self.value), spec)


class Verdict(_Word):
    """Whether a plan meets its spec (and every hard constraint) over the chi checked.

    ``satisfied``/``violated`` from sampling checks (verify, falsify: nothing proved beyond the
    chi evaluated); ``certified``/``violated``/``inconclusive`` from the certifier, which
    reasons about the whole chi box.
    """

    SATISFIED = "satisfied"
    CERTIFIED = "certified"
    VIOLATED = "violated"
    INCONCLUSIVE = "inconclusive"

    @property
    def holds(self) -> bool:
        """True for satisfied and certified."""
        return self in (Verdict.SATISFIED, Verdict.CERTIFIED)


class PlanStatus(_Word):
    """How planning ended: the worst case the adversary found satisfies the spec (robust),
    does not (not-robust), no design can satisfy it, proven by an upper bound below zero
    (infeasible), or the optimiser or solver failed (failed)."""

    ROBUST = "robust"
    NOT_ROBUST = "not-robust"
    INFEASIBLE = "infeasible"
    FAILED = "failed"


def verdict_of(holds: bool) -> Verdict:
    """SATISFIED if ``holds``, else VIOLATED (a sampling check's verdict)."""
    return Verdict.SATISFIED if holds else Verdict.VIOLATED
