"""Judging a plan file: verification at sampled chi (``verify_plan``), the adversary
against a plan (``falsify_plan``), the outcomes CI reports are built from, and the plan file
itself (``write_plan``, ``load_plan``)."""

from __future__ import annotations

from ._falsify_plan import FalsifyReport as FalsifyReport
from ._falsify_plan import check_falsify_options as check_falsify_options
from ._falsify_plan import falsify_document as falsify_document
from ._falsify_plan import falsify_plan as falsify_plan
from ._outcomes import certify_constraint_outcomes as certify_constraint_outcomes
from ._outcomes import certify_outcomes as certify_outcomes
from ._outcomes import constraint_outcomes as constraint_outcomes
from ._outcomes import plan_locations as plan_locations
from ._planfile import SCHEMA_VERSION as SCHEMA_VERSION
from ._planfile import LoadedPlan as LoadedPlan
from ._planfile import load_plan as load_plan
from ._planfile import mission_digest as mission_digest
from ._planfile import plan_document as plan_document
from ._planfile import write_plan as write_plan
from ._verify import CertifyBudget as CertifyBudget
from ._verify import VerifyReport as VerifyReport
from ._verify import check_verify_options as check_verify_options
from ._verify import plan_smoothing as plan_smoothing
from ._verify import verify_document as verify_document
from ._verify import verify_plan as verify_plan

__all__ = [
    "SCHEMA_VERSION",
    "CertifyBudget",
    "FalsifyReport",
    "LoadedPlan",
    "VerifyReport",
    "certify_constraint_outcomes",
    "certify_outcomes",
    "check_falsify_options",
    "check_verify_options",
    "constraint_outcomes",
    "falsify_document",
    "falsify_plan",
    "load_plan",
    "mission_digest",
    "plan_document",
    "plan_locations",
    "plan_smoothing",
    "verify_document",
    "verify_plan",
    "write_plan",
]
