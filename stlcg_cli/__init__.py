"""stlplan: robust planning from Signal Temporal Logic specifications.

The public API, by layer (everything else is internal and may change):

- STL: ``parse_formula``, ``parse_expression``, ``format_formula``, the horizons and
  ``signal_names``; ``robustness`` (one call) and ``compile_formula`` (a JAX function).
- Missions and models: ``load_mission``/``parse_mission`` -> ``Mission``; ``get_model``,
  ``model_ids``, ``Model``; ``simulate``, ``rollout_fn``, ``robustness_fn``, the spaces.
- Planning: ``settings_for`` -> ``PlannerSettings``, ``plan`` -> ``PlanResult`` (its
  ``status`` a ``PlanStatus``); ``write_plan``/``load_plan`` -> ``LoadedPlan``.
- Judging a plan: ``verify_plan`` -> ``VerifyReport``, ``falsify_plan`` -> ``FalsifyReport``
  (the ``Falsifier`` underneath), ``certify_plan`` -> ``CertifyResult``; each has a
  ``verdict`` (a ``Verdict``) and a ``*_document`` function giving the CLI's JSON report.
- Errors: ``SpecError`` for any bad input, with its location.

The parser and analysis are plain Python; names that need JAX are imported on first use so
that ``import stlcg_cli`` (and the CLI's ``--help``) stays fast. The surface is written once,
below: the plain imports, and the imports under ``TYPE_CHECKING`` (what type checkers read),
which ``__getattr__`` performs on first use. ``__all__`` is both (``tests/test_api.py``).
"""

from __future__ import annotations

import ast as _ast
from functools import cache as _cache
from pathlib import Path as _Path
from typing import TYPE_CHECKING, Any

from .errors import SpecError as SpecError
from .stl.analysis import future_horizon as future_horizon
from .stl.analysis import past_horizon as past_horizon
from .stl.analysis import signal_names as signal_names
from .stl.analysis import smoothing_error_bound as smoothing_error_bound
from .stl.parser import parse_expression as parse_expression
from .stl.parser import parse_formula as parse_formula
from .stl.printer import format_formula as format_formula
from .verdicts import PlanStatus as PlanStatus
from .verdicts import Verdict as Verdict

__version__ = "0.1.0"

if TYPE_CHECKING:
    from .certify import Certifier as Certifier
    from .certify import CertifyResult as CertifyResult
    from .certify import certify_document as certify_document
    from .certify import certify_plan as certify_plan
    from .dynamics.base import Model as Model
    from .dynamics.registry import get_model as get_model
    from .dynamics.registry import model_ids as model_ids
    from .judging import CertifyBudget as CertifyBudget
    from .judging import FalsifyReport as FalsifyReport
    from .judging import LoadedPlan as LoadedPlan
    from .judging import VerifyReport as VerifyReport
    from .judging import falsify_document as falsify_document
    from .judging import falsify_plan as falsify_plan
    from .judging import load_plan as load_plan
    from .judging import plan_document as plan_document
    from .judging import verify_document as verify_document
    from .judging import verify_plan as verify_plan
    from .judging import write_plan as write_plan
    from .mission.loader import load_mission as load_mission
    from .mission.loader import parse_mission as parse_mission
    from .mission.model import Mission as Mission
    from .mission.simulate import initial_theta as initial_theta
    from .mission.simulate import robustness_fn as robustness_fn
    from .mission.simulate import rollout_fn as rollout_fn
    from .mission.simulate import simulate as simulate
    from .mission.spaces import chi_from_values as chi_from_values
    from .mission.spaces import design_space as design_space
    from .mission.spaces import exogenous_space as exogenous_space
    from .mission.spaces import theta_arrays as theta_arrays
    from .planning import PlannerSettings as PlannerSettings
    from .planning import PlanResult as PlanResult
    from .planning import Round as Round
    from .planning import plan as plan
    from .planning import settings_for as settings_for
    from .problem import Falsifier as Falsifier
    from .problem import FalsifyResult as FalsifyResult
    from .problem import FalsifySettings as FalsifySettings
    from .stl.compile import compile_formula as compile_formula
    from .stl.compile import signal_table as signal_table
    from .stl.evaluate import robustness as robustness


@_cache
def _surface() -> tuple[dict[str, str], tuple[str, ...]]:
    """(name -> module of every import under ``TYPE_CHECKING``, every public name), read
    from this file: the surface is written once."""
    tree = _ast.parse(_Path(__file__).read_text(encoding="utf-8"))
    lazy: dict[str, str] = {}
    eager: list[str] = []
    for node in tree.body:
        if isinstance(node, _ast.If) and isinstance(node.test, _ast.Name) and (
                node.test.id == "TYPE_CHECKING"):
            for item in node.body:
                if isinstance(item, _ast.ImportFrom):
                    lazy.update({a.name: f"{__name__}.{item.module}" for a in item.names})
        elif isinstance(node, _ast.ImportFrom) and node.level:
            eager += [a.name for a in node.names if a.asname == a.name]
    return lazy, tuple(sorted({*eager, *lazy, "__version__"}))


def __getattr__(name: str) -> Any:
    if name == "__all__":
        return list(_surface()[1])
    module = _surface()[0].get(name)
    if module is not None:
        import importlib

        return getattr(importlib.import_module(module), name)
    raise AttributeError(f"module 'stlcg_cli' has no attribute {name!r}")


def __dir__() -> list[str]:
    return [*globals(), *_surface()[1]]
