"""The planner's settings: defaults, the mission's ``planner:`` block, then explicit overrides,
each checked (``settings_for``)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields, replace
from enum import Enum
from typing import Any

from ..choices import Method as Method
from ..choices import Objective as Objective
from ..choices import SearchMode as SearchMode
from ..errors import SettingError, SpecError
from ..limits import check_count, check_smoothing
from ..mission.model import Mission
from ..problem import CONSTRAINT_WEIGHT, OBJECTIVES, FalsifySettings
from ..search import SearchSettings
from ..search import validate as validate_search

METHODS = tuple(m.value for m in Method)


@dataclass(frozen=True)
class PlannerSettings:
    """Every setting of a planning run (the mission's ``planner:`` block, then flags)."""

    method: str = "cg"
    initial_examples: int = 8
    max_rounds: int = 10
    #: cg: counterexamples added per round (the worst case, then its runners-up)
    counterexamples: int = 1
    smoothing: float = 1000.0
    tolerance: float = 0.1
    inner_iterations: int = 500
    learning_rate: float = 0.05
    objective: str = "mean"
    temperature: float = 10.0
    dr_examples: int = 32
    adversary_budget: int = 512
    adversary_restarts: int = 16
    adversary_iterations: int = 100
    mip_time_limit: float = 60.0
    mip_facets: int = 16
    #: mu of the exact penalty on hard-constraint violation (see ``problem.Problem``).
    constraint_weight: float = CONSTRAINT_WEIGHT
    # the global search for the starting design (see ``search``)
    search: str = "auto"
    starts: int = 16
    continuation: bool = True
    mip_seed: str = "auto"
    mip_seed_time_limit: float = 15.0
    #: the MILP that bounds the robustness any design reaches (proves infeasibility)
    bound_time_limit: float = 30.0

    def falsify_settings(self) -> FalsifySettings:
        return FalsifySettings(
            budget=self.adversary_budget,
            restarts=self.adversary_restarts,
            iterations=self.adversary_iterations,
        )

    def search_settings(self) -> SearchSettings:
        return SearchSettings(
            mode=self.search,
            starts=self.starts,
            continuation=self.continuation,
            mip_seed=self.mip_seed,
            mip_time_limit=self.mip_seed_time_limit,
            bound_time_limit=self.bound_time_limit,
            mip_facets=self.mip_facets,
            smoothing=self.smoothing,
            iterations=self.inner_iterations,
            learning_rate=self.learning_rate,
            objective=self.objective,
            temperature=self.temperature,
        )


#: planner: keys of a mission file, each the PlannerSettings field of the same name.
_FROM_MISSION = (
    "method",
    "initial_examples",
    "max_rounds",
    "counterexamples",
    "smoothing",
    "tolerance",
    "inner_iterations",
    "adversary_iterations",
    "objective",
    "dr_examples",
    "mip_time_limit",
    "mip_facets",
    "search",
    "starts",
    "continuation",
    "mip_seed",
    "mip_seed_time_limit",
    "bound_time_limit",
)


def settings_for(mission: Mission, overrides: Mapping[str, Any] | None = None) -> PlannerSettings:
    """Defaults, then the mission's planner block, then explicit overrides (None = unset)."""
    values: dict[str, Any] = {}
    for key in _FROM_MISSION:
        if key in mission.planner:
            values[key] = mission.planner[key]
    known = {f.name for f in fields(PlannerSettings)}
    for key, value in (overrides or {}).items():
        if key not in known:
            raise SpecError(f"unknown planner setting '{key}'")
        if value is not None:
            values[key] = value.value if isinstance(value, Enum) else value
    settings = replace(PlannerSettings(), **values)
    check_settings(settings)
    return settings


def check_settings(settings: PlannerSettings) -> None:
    """SettingError (naming the setting) for a value out of its domain."""
    if settings.method not in METHODS:
        raise SettingError(f"{_label('method')} must be one of {', '.join(METHODS)}, got "
                           f"'{settings.method}'", "method")
    if settings.objective not in OBJECTIVES:
        raise SettingError(f"{_label('objective')} must be one of {', '.join(OBJECTIVES)}, "
                           f"got '{settings.objective}'", "objective")
    for name in ("initial_examples", "max_rounds", "counterexamples", "inner_iterations",
                 "dr_examples", "adversary_budget", "adversary_restarts",
                 "adversary_iterations", "starts"):
        value = int(getattr(settings, name))
        if value < 1:
            raise SettingError(f"{_label(name)} must be at least 1, got {value}", name)
        try:
            check_count(name, value, option=_label(name))
        except SpecError as err:
            raise SettingError(err.message, name) from None
    for name in ("mip_time_limit", "mip_seed_time_limit", "bound_time_limit"):
        seconds = float(getattr(settings, name))
        if not (seconds > 0 and math.isfinite(seconds)):
            raise SettingError(f"{_label(name)} must be a positive number of seconds, got "
                               f"{seconds:g}", name)
    if int(settings.mip_facets) < 4:
        raise SettingError(f"{_label('mip_facets')} must be at least 4, got "
                           f"{settings.mip_facets}", "mip_facets")
    try:
        check_smoothing(float(settings.smoothing), _label("smoothing"))
    except SpecError as err:
        raise SettingError(err.message, "smoothing") from None
    if not (float(settings.tolerance) >= 0 and math.isfinite(float(settings.tolerance))):
        raise SettingError(f"{_label('tolerance')} must be a non-negative number, got "
                           f"{settings.tolerance}", "tolerance")
    if not (settings.constraint_weight > 0 and math.isfinite(settings.constraint_weight)):
        raise SettingError(f"{_label('constraint_weight')} must be a positive number, got "
                           f"{settings.constraint_weight}", "constraint_weight")
    validate_search(settings.search_settings())


def _label(name: str) -> str:
    """A planner setting as messages name it (a caller may add where it came from)."""
    return f"planner setting {name}"


def settings_dict(settings: PlannerSettings) -> dict[str, Any]:
    """The settings as a plain dict (for the plan file)."""
    return asdict(settings)
