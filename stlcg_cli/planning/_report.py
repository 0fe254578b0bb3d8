"""The parts of a plan's record computed from its final design: notes on the hard
constraints the adversary found violated, and the cost terms at the nominal chi."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from ..jaxsetup import put, report_options
from ..lowerings import KeptOnce, mission_identity
from ..mission.spaces import Theta
from ..problem import FalsifyResult, Problem, kept


def constraint_notes(worst: FalsifyResult, dt: float) -> list[str]:
    """One note per hard constraint the adversary found violated."""
    return [
        f"constraint '{name}' is violated by {-float(margin):.6g} at t = {int(step) * dt:g} s "
        "on the adversary's worst chi for it"
        for name, margin, step in zip(worst.constraint_names, worst.constraint_margins,
                                      worst.constraint_steps)
        if margin < 0
    ]


def cost_terms(problem: Problem, theta: Theta) -> dict[str, float]:
    """The cost terms of theta at the nominal chi: ``effort`` (dt sum ||u||_1) and the
    weighted ``effort_cost``, ``state_cost``, ``input_cost``, ``terminal_cost`` and their
    ``total`` (J without the robustness term)."""
    dtype = next(iter(theta.values())).dtype
    nominal = put(problem.chi.nominal, dtype)

    def terms_of(th: Theta, chi: jax.Array) -> jax.Array:
        return jnp.concatenate([problem.effort(th, chi)[None], problem.quadratic(th, chi)])

    # one small program, not an eager rollout (dozens of one-op compiles)
    report = kept(problem, ("cost-terms",), lambda: KeptOnce(
        terms_of, mission_identity(problem.mission, "cost-terms", problem.smoothing,
                                   problem.constraint_weight), report_options()))
    terms = report(theta, nominal)
    effort_value, state, control, terminal = (float(v) for v in np.asarray(terms))
    weighted = float(problem.mission.cost.effort_weight) * effort_value
    return {
        "effort": effort_value,
        "effort_cost": weighted,
        "state_cost": state,
        "input_cost": control,
        "terminal_cost": terminal,
        "total": weighted + state + control + terminal,
    }

