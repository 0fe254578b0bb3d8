"""The planning problem as JAX functions, and what works on it below both the planner and
the certifier: the spaces, exact and smooth robustness and the cost (``Problem``), the
adversary (``Falsifier``), the design optimiser, the programs kept per process, interval
arithmetic and affine forms over a box, and the bounds no design can pass."""

from __future__ import annotations

from . import _inclusion as inclusion  # interval arithmetic (inclusion functions)
from ._bounds import NOTHING as NOTHING
from ._bounds import TOLERANCE as TOLERANCE
from ._bounds import UpperBound as UpperBound
from ._bounds import interval_bound as interval_bound
from ._bounds import summary as summary
from ._bounds import tighter as tighter
from ._exprbounds import VERTEX_DIMS as VERTEX_DIMS
from ._exprbounds import Affine as Affine
from ._exprbounds import ExpressionBounder as ExpressionBounder
from ._exprbounds import Form as Form
from ._exprbounds import affine_norm as affine_norm
from ._exprbounds import to_pair as to_pair
from ._falsify import Falsifier as Falsifier
from ._falsify import FalsifyResult as FalsifyResult
from ._falsify import FalsifySettings as FalsifySettings
from ._inclusion import Pair as Pair
from ._optimize import OBJECTIVES as OBJECTIVES
from ._optimize import SteppedOptimizerFn as SteppedOptimizerFn
from ._optimize import ThetaResult as ThetaResult
from ._optimize import combine_examples as combine_examples
from ._optimize import example_loss as example_loss
from ._optimize import make_theta_optimizer as make_theta_optimizer
from ._optimize import projected_adam as projected_adam
from ._problem import CONSTRAINT_WEIGHT as CONSTRAINT_WEIGHT
from ._problem import Problem as Problem
from ._problem import ThetaChiFn as ThetaChiFn
from ._problem import corners as corners
from ._problem import latin_hypercube as latin_hypercube
from ._problem import make_problem as make_problem
from ._problem import sample_uniform as sample_uniform
from ._programs import forget as forget
from ._programs import kept as kept

__all__ = [
    "CONSTRAINT_WEIGHT",
    "NOTHING",
    "OBJECTIVES",
    "TOLERANCE",
    "VERTEX_DIMS",
    "Affine",
    "ExpressionBounder",
    "Falsifier",
    "FalsifyResult",
    "FalsifySettings",
    "Form",
    "Pair",
    "Problem",
    "SteppedOptimizerFn",
    "ThetaChiFn",
    "ThetaResult",
    "UpperBound",
    "affine_norm",
    "combine_examples",
    "corners",
    "example_loss",
    "forget",
    "inclusion",
    "interval_bound",
    "kept",
    "latin_hypercube",
    "make_problem",
    "make_theta_optimizer",
    "projected_adam",
    "sample_uniform",
    "summary",
    "tighter",
    "to_pair",
]
