"""Missions as mixed-integer linear programs, solved by HiGHS: the program builder and its
solve (``solve_mip``), the exact STL encoding, the staged global step for long horizons
(``solve_staged``), and the upper bound a relaxed program proves (``milp_bound``)."""

from __future__ import annotations

from ._bound import PendingBound as PendingBound
from ._bound import milp_applies as milp_applies
from ._bound import milp_bound as milp_bound
from ._bound import surrogate_stretch as surrogate_stretch
from ._build import CONSTRAINT_SLACK as CONSTRAINT_SLACK
from ._build import QUADRATIC_TANGENTS as QUADRATIC_TANGENTS
from ._build import MipPlan as MipPlan
from ._build import MipReport as MipReport
from ._build import check_encodable as check_encodable
from ._build import fixed_gain as fixed_gain
from ._build import solve_mip as solve_mip
from ._encode import StlEncoder as StlEncoder
from ._milp import LinExpr as LinExpr
from ._milp import Milp as Milp
from ._milp import MilpSolution as MilpSolution
from ._predicates import NotEncodableError as NotEncodableError
from ._staged import COARSE_SAMPLES as COARSE_SAMPLES
from ._staged import Stage as Stage
from ._staged import StagedPlan as StagedPlan
from ._staged import coarsening as coarsening
from ._staged import solve_staged as solve_staged
from ._values import UNUSED as UNUSED
from ._values import Bounded as Bounded
from ._values import Value as Value
from ._values import value_at as value_at
from ._values import value_bounds as value_bounds

__all__ = [
    "COARSE_SAMPLES",
    "CONSTRAINT_SLACK",
    "QUADRATIC_TANGENTS",
    "UNUSED",
    "Bounded",
    "LinExpr",
    "Milp",
    "MilpSolution",
    "MipPlan",
    "MipReport",
    "NotEncodableError",
    "PendingBound",
    "Stage",
    "StagedPlan",
    "StlEncoder",
    "Value",
    "check_encodable",
    "coarsening",
    "fixed_gain",
    "milp_applies",
    "milp_bound",
    "solve_mip",
    "solve_staged",
    "surrogate_stretch",
    "value_at",
    "value_bounds",
]
