"""Certified worst-case robustness over the whole chi box (`stlplan certify`).

Sound lower bounds on a plan's exact robustness over boxes of exogenous parameters (affine
forms for closed loops affine in chi, interval arithmetic through the step otherwise),
interval evaluation of the formula tree, and branch and bound.
"""

from ._affine import affine_loop as affine_loop
from ._affine import structurally_affine as structurally_affine
from ._boxbounds import BoxBounder as BoxBounder
from ._boxbounds import Limiting as Limiting
from ._boxbounds import margin_bounds as margin_bounds
from ._intervals import collect_predicates as collect_predicates
from ._intervals import formula_bounds as formula_bounds
from ._report import certify_document as certify_document
from ._results import CERTIFIED as CERTIFIED
from ._results import INCONCLUSIVE as INCONCLUSIVE
from ._results import VIOLATED as VIOLATED
from ._results import CertifyResult as CertifyResult
from ._search import Certifier as Certifier
from ._search import certify_plan as certify_plan
from ._search import check_budget as check_budget
from ._stepbounds import IV as IV
from ._stepbounds import interval_eval_jaxpr as interval_eval_jaxpr
from ._stepbounds import interval_rollout_fn as interval_rollout_fn

__all__ = [
    "CERTIFIED",
    "INCONCLUSIVE",
    "IV",
    "VIOLATED",
    "BoxBounder",
    "Certifier",
    "CertifyResult",
    "Limiting",
    "affine_loop",
    "certify_document",
    "certify_plan",
    "check_budget",
    "collect_predicates",
    "formula_bounds",
    "interval_eval_jaxpr",
    "interval_rollout_fn",
    "margin_bounds",
    "structurally_affine",
]
