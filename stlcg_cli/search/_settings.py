"""The global search's settings (``SearchSettings``, checked by ``validate``), its constants,
and the callables it takes."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import jax

from ..choices import SearchMode
from ..errors import SpecError
from ..mission.spaces import Theta
from ..problem import ThetaResult

SEARCH_MODES = tuple(m.value for m in SearchMode)
MIP_SEED_MODES = ("auto", "on", "off")
#: The continuation's stages, as factors of the mission's smoothing k (the last is k itself).
CONTINUATION = (0.01, 0.1, 1.0)
#: Kinds of drawn starts, in the order they cycle through the batch after the initial design.
DRAWN_KINDS = ("random", "constant", "near")
#: Half-width of a "near" start's box around the initial design, as a fraction of the box.
NEAR = 0.1

#: The planner's compiled (theta0, examples, mask) -> ThetaResult.
OptimizerFn = Callable[[Theta, jax.Array, jax.Array], ThetaResult]
#: (theta, examples, mask) -> a scalar: a loss or a score over the masked examples.
ExamplesFn = Callable[[Theta, jax.Array, jax.Array], jax.Array]
#: (theta, examples, mask, k) -> the example loss at smoothing k.
LossAtFn = Callable[[Theta, jax.Array, jax.Array, jax.Array], jax.Array]


@dataclass(frozen=True)
class SearchSettings:
    """How the starting design is searched for (see ``search``)."""

    mode: str = "auto"  # auto: if the local optimum for the nominal chi violates it; always
    starts: int = 16  # designs optimised together in the batch (the initial one included)
    continuation: bool = True
    mip_seed: str = "auto"  # auto: if linear, encodable, HiGHS present, best batch rho <= 0
    mip_time_limit: float = 15.0
    #: the upper-bound MILP's time limit (runs beside the MIP seed: see ``bounds``)
    bound_time_limit: float = 30.0
    mip_facets: int = 16
    smoothing: float = 1000.0  # the mission's k: the continuation's last stage
    iterations: int = 500  # optimiser steps per stage
    learning_rate: float = 0.05
    objective: str = "mean"
    temperature: float = 10.0

    def schedule(self) -> tuple[float, ...]:
        """The continuation's k, stage by stage."""
        if not self.continuation:
            return (float(self.smoothing),)
        return tuple(float(self.smoothing) * f for f in CONTINUATION)



def validate(settings: SearchSettings) -> None:
    """SpecError for a setting out of range."""
    if settings.mode not in SEARCH_MODES:
        raise SpecError(f"search must be one of {', '.join(SEARCH_MODES)}, got "
                        f"'{settings.mode}'")
    if settings.mip_seed not in MIP_SEED_MODES:
        raise SpecError(f"mip_seed must be one of {', '.join(MIP_SEED_MODES)}, got "
                        f"'{settings.mip_seed}'")
    if int(settings.starts) < 1:
        raise SpecError(f"starts must be at least 1, got {settings.starts}")
    if not settings.mip_time_limit > 0:
        raise SpecError(f"mip_seed_time_limit must be positive, got {settings.mip_time_limit}")
    if not settings.bound_time_limit > 0:
        raise SpecError(f"bound_time_limit must be positive, got {settings.bound_time_limit}")
