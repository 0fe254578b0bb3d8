"""Warnings for a mission's spec and formulas (``a == b``), placed in the mission file."""

from __future__ import annotations

from ..errors import SpecError
from ..stl.parser import parse_formula
from ..stl.traps import formula_warnings
from .model import Mission
from .positions import mission_locations


def mission_warnings(mission: Mission) -> list[SpecError]:
    """Located warnings (not raised) for the traps in every named formula and the spec."""
    where = mission_locations(mission.text, mission.source)
    texts: list[tuple[str | None, str]] = [*mission.formula_texts.items(),
                                           (None, mission.spec_text)]
    out: list[SpecError] = []
    for name, text in texts:
        if not text:
            continue
        try:
            formula = parse_formula(text, resolve=False, regions=mission.regions,
                                    groups=mission.groups, agents=mission.agents)
        except SpecError:  # the loader accepted it; nothing to warn about if it cannot parse
            continue
        for warning in formula_warnings(formula, text=text):
            out.append(where.relocate(warning, name))
    return out
