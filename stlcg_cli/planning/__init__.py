"""The planners over a mission: counterexample-guided Gauss-Seidel (cg), domain
randomisation (dr), the nominal chi alone and the mixed-integer baseline (mip); their
settings (``PlannerSettings``, ``settings_for``) and result (``PlanResult``)."""

from __future__ import annotations

from ._constraints import check_initial_feasibility as check_initial_feasibility
from ._planner import RETRY_STEPS as RETRY_STEPS
from ._planner import falsifier_for as falsifier_for
from ._planner import optimise_round as optimise_round
from ._planner import plan as plan
from ._planner import problem_for as problem_for
from ._result import PlanResult as PlanResult
from ._result import ProgressFn as ProgressFn
from ._result import Round as Round
from ._settings import METHODS as METHODS
from ._settings import PlannerSettings as PlannerSettings
from ._settings import settings_dict as settings_dict
from ._settings import settings_for as settings_for

__all__ = [
    "METHODS",
    "RETRY_STEPS",
    "PlanResult",
    "PlannerSettings",
    "ProgressFn",
    "Round",
    "check_initial_feasibility",
    "falsifier_for",
    "optimise_round",
    "plan",
    "problem_for",
    "settings_dict",
    "settings_for",
]
