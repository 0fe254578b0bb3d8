"""Certified worst-case robustness over the whole chi box (`stlplan certify`).

Sound lower bounds on a plan's exact robustness over boxes of exogenous parameters (affine
forms for closed loops affine in chi, interval arithmetic through the step otherwise),
interval evaluation of the formula tree, and branch and bound.
"""

from .boxbounds import BoxBounder as BoxBounder
from .boxbounds import Limiting as Limiting
from .report import certify_document as certify_document
from .results import CERTIFIED as CERTIFIED
from .results import INCONCLUSIVE as INCONCLUSIVE
from .results import VIOLATED as VIOLATED
from .results import CertifyResult as CertifyResult
from .search import Certifier as Certifier
from .search import certify_plan as certify_plan

__all__ = [
    "CERTIFIED",
    "INCONCLUSIVE",
    "VIOLATED",
    "BoxBounder",
    "Certifier",
    "CertifyResult",
    "Limiting",
    "certify_document",
    "certify_plan",
]
