"""The global search for the planner's starting design: the gate, the mixed-integer seed,
the batched multi-start under a smoothing continuation, and the report of what won."""

from __future__ import annotations

from ._multistart import MultiStart as MultiStart
from ._multistart import draw_starts as draw_starts
from ._multistart import loss_at as loss_at
from ._multistart import worst_example_fn as worst_example_fn
from ._report import MipSeedReport as MipSeedReport
from ._report import SearchReport as SearchReport
from ._report import Start as Start
from ._report import StartScore as StartScore
from ._search import search_start as search_start
from ._settings import CONTINUATION as CONTINUATION
from ._settings import DRAWN_KINDS as DRAWN_KINDS
from ._settings import MIP_SEED_MODES as MIP_SEED_MODES
from ._settings import NEAR as NEAR
from ._settings import SEARCH_MODES as SEARCH_MODES
from ._settings import ExamplesFn as ExamplesFn
from ._settings import LossAtFn as LossAtFn
from ._settings import OptimizerFn as OptimizerFn
from ._settings import SearchSettings as SearchSettings
from ._settings import validate as validate

__all__ = [
    "CONTINUATION",
    "DRAWN_KINDS",
    "MIP_SEED_MODES",
    "NEAR",
    "SEARCH_MODES",
    "ExamplesFn",
    "LossAtFn",
    "MipSeedReport",
    "MultiStart",
    "OptimizerFn",
    "SearchReport",
    "SearchSettings",
    "Start",
    "StartScore",
    "draw_starts",
    "loss_at",
    "search_start",
    "validate",
    "worst_example_fn",
]
