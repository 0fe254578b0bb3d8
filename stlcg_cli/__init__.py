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
    "robustness": "stlcg_cli.stl.compile",
    "compile_formula": "stlcg_cli.stl.compile",
    "signal_table": "stlcg_cli.stl.compile",
}

if TYPE_CHECKING:
    from .stl.compile import compile_formula as compile_formula
    from .stl.compile import robustness as robustness
    from .stl.compile import signal_table as signal_table


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'stlcg_cli' has no attribute {name!r}")


__all__ = [
    "SpecError",
    "compile_formula",
    "format_formula",
    "future_horizon",
    "parse_expression",
    "parse_formula",
    "past_horizon",
    "robustness",
    "signal_names",
    "signal_table",
    "smoothing_error_bound",
]
