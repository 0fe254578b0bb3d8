"""Plan a mission, as `stlplan plan` does: the mission's settings under the request's, the mip
method's inputs from their files, the plan, and its worst case checked for NaN."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import SpecError
from ..mission.model import Mission
from ..planning import PlanResult, ProgressFn, settings_for


@dataclass(frozen=True)
class PlanRequest:
    """What a caller asks of a planning run beyond the mission file.

    ``overrides``: planner settings by name (``PlannerSettings`` fields; None or absent: the
    mission's ``planner:`` block, else the default). ``seed``: None for the mission's
    ``planner.seed``, else 0. ``gain_from`` (a plan file whose gain K the MILP keeps fixed)
    and ``chi_file`` (the chi to plan for) are the mip method's."""

    overrides: Mapping[str, object] = field(default_factory=dict)
    seed: int | None = None
    gain_from: Path | None = None
    chi_file: Path | None = None


def plan_mission(mission: Mission, request: PlanRequest = PlanRequest(),
                 progress: ProgressFn | None = None) -> PlanResult:
    """Plan for ``mission`` as ``request`` asks (see ``planning.plan``); SpecError for bad
    input, NumericalError if the worst case's robustness is NaN (naming where it arose)."""
    from ..mission.nan import check_robustness
    from ..planning import plan

    settings = settings_for(mission, request.overrides)
    examples, gain = mip_inputs(mission, settings.method, request.gain_from, request.chi_file)
    seed = request.seed
    if seed is None:
        seed = int(mission.planner.get("seed", 0))  # type: ignore[call-overload]  # validated by the loader
    result = plan(mission, settings, seed=seed, progress=progress, mip_examples=examples,
                  mip_gain=gain)
    check_robustness(mission, result.theta, result.worst.chi, result.worst.rho,
                     "the worst-case robustness")
    return result


def mip_inputs(mission: Mission, method: str, gain_from: Path | None, chi_file: Path | None
               ) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The examples and fixed gain that a chi file and a plan file give the mip method."""
    if method != "mip":
        if gain_from is not None or chi_file is not None:
            raise SpecError("--gain-from and --chi-file are options of --method mip")
        return None, None
    examples = gain = None
    if chi_file is not None:
        from ..mission.chifile import read_chi_file
        from ..mission.spaces import chi_from_values, exogenous_space

        space = exogenous_space(mission)
        rows = read_chi_file(chi_file)
        examples = np.stack([chi_from_values(space, row, where=f"{chi_file}[{i}]")
                             for i, row in enumerate(rows)])
    if gain_from is not None:
        from ..judging import load_plan

        loaded = load_plan(gain_from)
        if "K" not in loaded.theta:
            raise SpecError(f"{gain_from}: the plan has no gain K (an open-loop design)")
        gain = np.asarray(loaded.theta["K"], float)
    return examples, gain


def rounds_of(mission: Mission, request: PlanRequest) -> int:
    """The rounds a run may take (cg's max_rounds, else one): a progress bar's length."""
    settings = settings_for(mission, request.overrides)
    return settings.max_rounds if settings.method == "cg" else 1
