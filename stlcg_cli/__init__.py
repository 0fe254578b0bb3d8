"""stlplan: robust planning from Signal Temporal Logic specifications.

The parser and analysis are plain Python; names that need JAX are imported on first use so
that ``import stlcg_cli`` (and the CLI's ``--help``) stays fast.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .errors import SpecError as SpecError
from .stl.analysis import future_horizon as future_horizon
from .stl.analysis import past_horizon as past_horizon
from .stl.analysis import signal_names as signal_names
from .stl.analysis import smoothing_error_bound as smoothing_error_bound
from .stl.parser import parse_expression as parse_expression
from .stl.parser import parse_formula as parse_formula
from .stl.printer import format_formula as format_formula

__version__ = "0.1.0"

_LAZY = {
    "robustness": "stlcg_cli.stl.evaluate",
    "compile_formula": "stlcg_cli.stl.compile",
    "signal_table": "stlcg_cli.stl.compile",
    "load_mission": "stlcg_cli.mission.loader",
    "parse_mission": "stlcg_cli.mission.loader",
    "simulate": "stlcg_cli.mission.simulate",
    "rollout_fn": "stlcg_cli.mission.simulate",
    "robustness_fn": "stlcg_cli.mission.simulate",
    "initial_theta": "stlcg_cli.mission.simulate",
    "exogenous_space": "stlcg_cli.mission.spaces",
    "design_space": "stlcg_cli.mission.spaces",
    "chi_from_values": "stlcg_cli.mission.spaces",
    "get_model": "stlcg_cli.dynamics.registry",
}

if TYPE_CHECKING:
    from .dynamics.registry import get_model as get_model
    from .mission.loader import load_mission as load_mission
    from .mission.loader import parse_mission as parse_mission
    from .mission.simulate import initial_theta as initial_theta
    from .mission.simulate import robustness_fn as robustness_fn
    from .mission.simulate import rollout_fn as rollout_fn
    from .mission.simulate import simulate as simulate
    from .mission.spaces import chi_from_values as chi_from_values
    from .mission.spaces import design_space as design_space
    from .mission.spaces import exogenous_space as exogenous_space
    from .stl.compile import compile_formula as compile_formula
    from .stl.compile import signal_table as signal_table
    from .stl.evaluate import robustness as robustness


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'stlcg_cli' has no attribute {name!r}")


__all__ = [
    "SpecError",
    "chi_from_values",
    "compile_formula",
    "design_space",
    "exogenous_space",
    "format_formula",
    "future_horizon",
    "get_model",
    "initial_theta",
    "load_mission",
    "parse_expression",
    "parse_formula",
    "parse_mission",
    "past_horizon",
    "robustness",
    "robustness_fn",
    "rollout_fn",
    "signal_names",
    "signal_table",
    "simulate",
    "smoothing_error_bound",
]
