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
from .verdicts import PlanStatus as PlanStatus
from .verdicts import Verdict as Verdict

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
    "theta_arrays": "stlcg_cli.mission.spaces",
    "get_model": "stlcg_cli.dynamics.registry",
    "plan": "stlcg_cli.planning._planner",
    "settings_for": "stlcg_cli.planning._planner",
    "PlannerSettings": "stlcg_cli.planning._planner",
    "PlanResult": "stlcg_cli.planning._planner",
    "Round": "stlcg_cli.planning._planner",
    "write_plan": "stlcg_cli.judging._planfile",
    "load_plan": "stlcg_cli.judging._planfile",
    "plan_document": "stlcg_cli.judging._planfile",
    "LoadedPlan": "stlcg_cli.judging._planfile",
    "Falsifier": "stlcg_cli.problem._falsify",
    "FalsifySettings": "stlcg_cli.problem._falsify",
    "FalsifyResult": "stlcg_cli.problem._falsify",
    "falsify_plan": "stlcg_cli.judging._falsify_plan",
    "falsify_document": "stlcg_cli.judging._falsify_plan",
    "FalsifyReport": "stlcg_cli.judging._falsify_plan",
    "verify_plan": "stlcg_cli.judging._verify",
    "verify_document": "stlcg_cli.judging._verify",
    "VerifyReport": "stlcg_cli.judging._verify",
    "CertifyBudget": "stlcg_cli.judging._verify",
    "certify_plan": "stlcg_cli.certify._search",
    "Certifier": "stlcg_cli.certify._search",
    "CertifyResult": "stlcg_cli.certify._results",
    "certify_document": "stlcg_cli.certify._report",
    "Mission": "stlcg_cli.mission.model",
    "Model": "stlcg_cli.dynamics.base",
    "model_ids": "stlcg_cli.dynamics.registry",
}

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


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'stlcg_cli' has no attribute {name!r}")


__all__ = [
    "Certifier",
    "CertifyBudget",
    "CertifyResult",
    "Falsifier",
    "FalsifyReport",
    "FalsifyResult",
    "FalsifySettings",
    "LoadedPlan",
    "Mission",
    "Model",
    "PlanResult",
    "PlanStatus",
    "PlannerSettings",
    "Round",
    "SpecError",
    "Verdict",
    "VerifyReport",
    "__version__",
    "certify_document",
    "certify_plan",
    "chi_from_values",
    "compile_formula",
    "design_space",
    "exogenous_space",
    "falsify_document",
    "falsify_plan",
    "format_formula",
    "future_horizon",
    "get_model",
    "initial_theta",
    "load_mission",
    "load_plan",
    "model_ids",
    "parse_expression",
    "parse_formula",
    "parse_mission",
    "past_horizon",
    "plan",
    "plan_document",
    "robustness",
    "robustness_fn",
    "rollout_fn",
    "settings_for",
    "signal_names",
    "signal_table",
    "simulate",
    "smoothing_error_bound",
    "theta_arrays",
    "verify_document",
    "verify_plan",
    "write_plan",
]
