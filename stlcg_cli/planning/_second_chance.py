"""cg's second chance: the global search, run after all once the rounds stall.

If the gate skipped the search (the nominal local optimum held) and, once half the rounds
are gone, the loop is still not robust and no longer improving, that optimum's margin is too
thin for the box. The search then runs on every example so far (counterexamples included),
and its winner replaces the current design only if the adversary agrees. A loop that is
still improving (the paper's missions converge over up to 10 rounds) is left alone.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..mission.spaces import Theta
from ..search import Start, search_start
from ._ahead import Started
from ._run import Run


def second_chance_round(run: Run) -> int:
    """The first round after which a second chance may run (never for single-round
    methods)."""
    rounds = run.rounds
    return max(2, rounds // 2) if not run.single and rounds >= 3 else rounds + 1


def has_stalled(before: tuple[float, float] | None, now: tuple[float, float]) -> bool:
    """Whether a cg round made no progress: its worst-case score min(rho, worst margin) rose
    by at most 1e-3 AND its objective over the examples fell by at most 1 %.

    Both, because the worst case alone can sit still while the plan improves: mission 2's
    sits at -2.0 for five rounds while its objective falls from 1.7 to 0.28, and it converges
    at round 6 without a search (with one, at round 5, it took 66 s instead of 20 s).
    """
    if before is None:
        return False
    (score0, objective0), (score, objective) = before, now
    return score - score0 <= 1e-3 and objective0 - objective <= 0.01 * abs(objective0)


def wanted(run: Run, started: Started, round_: int, stalled: bool) -> bool:
    """Whether the second chance runs after ``round_``."""
    return (second_chance_round(run) <= round_ < run.rounds and stalled
            and run.settings.search == "auto" and len(started.begin.report.scores) == 1)


def second_chance(run: Run, started: Started, theta: Theta, score: float, learn: np.ndarray,
                  round_: int) -> Theta:
    """Search on every example so far; the design to go on from (the winner, if the adversary
    finds it better than ``theta``'s worst-case ``score``). Records the search's report in
    ``started.begin`` and a note in ``run.notes``."""
    examples, mask = run.examples.on_device(run.dtype)
    retry = search_start(run.problem, replace(run.settings, search="always").search_settings(),
                         theta, examples, mask, started.optimizer, run.seed)
    begin = started.begin
    started.begin = Start(begin.theta, begin.result, replace(
        retry.report, reason=f"after round {round_} (not robust yet): {retry.report.reason}"))
    # The winner scores best on the examples; it replaces the current design only if the
    # adversary agrees (on the paper's missions the search's winner, a fresh start, held the
    # examples at 0.07 but failed the box by more than the design it would replace: 3 of 4
    # second chances turned a near miss into a failure).
    verdict = "kept the current design"
    if retry.report.best.rho > -math.inf:
        rival = started.falsifier(retry.theta, run.rng, learn[None])
        rival_score = min(rival.rho, rival.worst_margin)
        if rival_score > score:
            theta = retry.theta
            verdict = f"adopted: worst case {rival_score:.4g} against {score:.4g}"
        else:
            verdict = (f"kept the current design: the winner's worst case "
                       f"{rival_score:.4g} is no better than {score:.4g}")
    run.notes.append(f"round {round_}: not robust yet; the global search ran "
                     f"({started.begin.report.best.kind} start won; {verdict})")
    return theta
