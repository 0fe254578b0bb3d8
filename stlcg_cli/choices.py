"""The typed choices of the planner's settings: the planning methods, the global search's
modes and the loss over the examples. Their values are the words of the mission file and
the plan file; the CLI's options take them as they are (no JAX is imported here)."""

from __future__ import annotations

from enum import Enum


class Method(str, Enum):
    """The planning methods (``PlannerSettings.method``)."""

    cg = "cg"
    dr = "dr"
    nominal = "nominal"
    mip = "mip"


class SearchMode(str, Enum):
    """The global search's modes (``PlannerSettings.search``)."""

    auto = "auto"
    always = "always"
    off = "off"


class Objective(str, Enum):
    """How the examples' losses are combined (``PlannerSettings.objective``)."""

    mean = "mean"
    soft_worst = "soft-worst"
