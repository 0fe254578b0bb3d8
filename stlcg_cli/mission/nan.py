"""A NaN robustness of a mission is a numerical failure: find where it arose and say so."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ..errors import NumericalError
from .model import Mission


def check_robustness(
    mission: Mission,
    theta: Mapping[str, object],
    chi: object,
    rho: float,
    what: str = "the robustness",
) -> None:
    """Raise a NumericalError if ``rho`` (the robustness of ``theta`` at ``chi``) is NaN.

    The message names the sub-formula, predicate or signal definition where the NaN first
    arose and the time step, found by simulating ``chi`` once more and evaluating every part
    of the spec exactly (:func:`stlcg_cli.stl.diagnose.find_nan`).
    """
    if not math.isnan(float(rho)):
        return
    raise nan_error(mission, theta, chi, what)


def nan_error(mission: Mission, theta: Mapping[str, object], chi: object,
              what: str = "the robustness") -> NumericalError:
    """The NumericalError for a NaN robustness of ``theta`` at ``chi``, located."""
    import jax.numpy as jnp

    from ..stl.diagnose import nan_error as formula_nan_error
    from .simulate import simulate, table_names

    arrays = {k: jnp.asarray(v) for k, v in theta.items()}
    result = simulate(mission, arrays, np.asarray(chi, dtype=float)[None])
    return formula_nan_error(
        mission.spec, np.asarray(result["table"][0]), table_names(mission), mission.dt,
        what=what, source=mission.source, definitions=mission.signals,
    )
