"""The planners over a mission: counterexample-guided Gauss-Seidel (cg), domain
randomisation (dr), the nominal chi alone and the mixed-integer baseline (mip); their
settings (``PlannerSettings``, ``settings_for``) and result (``PlanResult``)."""

from __future__ import annotations

from ._ahead import RETRY_STEPS as RETRY_STEPS
from ._ahead import falsifier_for as falsifier_for
from ._ahead import optimise_round as optimise_round
from ._ahead import spare_core as spare_core
from ._constraints import check_initial_feasibility as check_initial_feasibility
from ._planner import plan as plan
from ._result import PlanResult as PlanResult
from ._result import ProgressFn as ProgressFn
from ._result import Round as Round
from ._run import problem_for as problem_for
from ._second_chance import has_stalled as has_stalled
from ._settings import METHODS as METHODS
from ._settings import Method as Method
from ._settings import Objective as Objective
from ._settings import PlannerSettings as PlannerSettings
from ._settings import SearchMode as SearchMode
from ._settings import settings_dict as settings_dict
from ._settings import settings_for as settings_for

__all__ = [
    "METHODS",
    "RETRY_STEPS",
    "Method",
    "Objective",
    "PlanResult",
    "PlannerSettings",
    "ProgressFn",
    "Round",
    "SearchMode",
    "check_initial_feasibility",
    "falsifier_for",
    "has_stalled",
    "optimise_round",
    "plan",
    "problem_for",
    "settings_dict",
    "settings_for",
    "spare_core",
]
