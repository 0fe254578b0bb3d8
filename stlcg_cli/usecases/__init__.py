"""What the commands do, as library calls: each takes a typed request and returns a typed
result, which the CLI renders (``plan_mission``)."""

from __future__ import annotations

from ._plan import PlanRequest as PlanRequest
from ._plan import mip_inputs as mip_inputs
from ._plan import plan_mission as plan_mission
from ._plan import rounds_of as rounds_of

__all__ = ["PlanRequest", "mip_inputs", "plan_mission", "rounds_of"]
