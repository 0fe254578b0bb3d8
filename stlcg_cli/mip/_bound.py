"""HiGHS's dual bound of a relaxed nominal MILP: an upper bound on the robustness any design
reaches, for linear dynamics and open-loop designs (see ``problem.interval_bound`` for the
bound that needs no solver).

The nominal MILP is relaxed: region tests by their affine surrogates, norms by polygons that
err upwards (``relax``), hard constraints without slack, the robustness alone as objective.
Its optimum is at least the best surrogate robustness of any design, so its dual bound b is
an upper bound on that, up to HiGHS's tolerances (1e-6).

A region's surrogate (``regions``) is the min of its face margins: inside a box it equals the
signed distance, outside it is -(largest per-axis excess), which is within a factor
``kappa`` (sqrt(d) for a d-dimensional box; for a polygon 1 / cos(half its largest exterior
angle)) of -(the distance). Every predicate's exact margin is therefore at most g(its
surrogate margin), g(z) = z for z <= 0 and kappa z above; g is increasing, so it commutes
with every min and max of the spec, and the exact robustness is at most g(the surrogate
robustness) <= g(the MILP's bound): the bound reported.

The MILP keeps its robustness at or above ``FLOOR`` = -2 ``TOLERANCE`` (a cut). Where no
design reaches that, HiGHS reports the MILP infeasible, often in presolve (a stepping stones
instance whose unconstrained MILP closed its gap below zero only after 262 s is proven so in
0.0 s), and the bound is ``FLOOR``, below -``TOLERANCE``: no plan. Where a design reaches
it, the cut leaves the optimum, and so the dual bound, as it was.
"""

from __future__ import annotations

import contextlib
import os
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

from ..errors import SpecError
from ..mission.model import Mission
from ..mission.spaces import exogenous_space
from ..problem import TOLERANCE, UpperBound

#: The cut on the MILP's robustness: infeasible means that no design reaches it.
FLOOR = -2 * TOLERANCE


def surrogate_stretch(mission: Mission) -> float:
    """kappa: the largest ratio of a region's distance to its surrogate's outside it (1 if no
    region has a surrogate)."""
    kappa = 1.0
    for region in mission.regions.values():
        stretch = getattr(region, "surrogate_stretch", None)
        if stretch is not None:
            kappa = max(kappa, float(stretch()))
    return kappa


def milp_applies(mission: Mission) -> str | None:
    """Why the MILP bound does not apply to the mission, or None if it does."""
    import importlib.util

    if mission.model.linear is None:
        return f"model '{mission.model.id}' is not linear"
    if mission.design.kind != "open-loop":
        return "the design is not open-loop (the MILP fixes a tracking design's gain)"
    if importlib.util.find_spec("highspy") is None:
        return "HiGHS is not installed (pip install 'stlplan[mip]')"
    return None


def milp_bound(mission: Mission, *, time_limit: float, facets: int = 16, seed: int = 0,
               stop: Callable[[], bool] | None = None) -> UpperBound | None:
    """HiGHS's dual bound of the nominal MILP, turned into a bound on the exact robustness
    (see the module docstring); None where it does not apply. Stops early once the bound is
    negative (no plan) or a design is found whose surrogate robustness is positive (the
    nominal problem is feasible: this bound cannot prove the contrary)."""
    if milp_applies(mission) is not None:
        return None
    from ._build import check_encodable, solve_mip

    start = time.perf_counter()
    try:
        check_encodable(mission, ignore_quadratic=True)
        space = exogenous_space(mission)
        solved = solve_mip(mission, space.nominal[None], time_limit=time_limit, facets=facets,
                           seed=seed, ignore_quadratic=True, surrogates=True, relax=True,
                           constraint_slack=0.0, effort=False, floor=FLOOR,
                           interrupt=lambda primal, dual: (dual < -TOLERANCE or primal > 0
                                                           or (stop is not None and stop())))
    except SpecError:
        return None
    report = solved.report
    kappa = surrogate_stretch(mission)
    if report.status == "infeasible":  # no design reaches FLOOR (the cut)
        value, why = FLOOR, ("no design satisfies the hard constraints with a robustness of "
                             f"at least {FLOOR:g}")
    else:
        dual = report.bound
        value = dual if dual <= 0 else kappa * dual
        why = ""
    shown = f"{report.bound:.6g}" if report.status != "infeasible" else f"< {FLOOR:g}"
    detail = (f"HiGHS's dual bound {shown} of the nominal MILP with its robustness kept at "
              f"or above {FLOOR:g} ({report.status}, "
              f"{report.binary} binaries, {report.solver_seconds:.1f} s): region tests by "
              f"their affine surrogates (kappa = {kappa:.4g}), norms by polygons erring "
              "upwards, hard constraints without slack; sound up to HiGHS's tolerances")
    n_x0 = len(space.state_index)
    point = tuple(float(v) for v in space.nominal[:n_x0]) if n_x0 else None
    return UpperBound(value, "milp", "the nominal start", detail,
                      time.perf_counter() - start, why, point)


class PendingBound:
    """``milp_bound`` on a thread of its own (HiGHS releases the GIL) at the lowest CPU
    priority, so that it takes only the time the planner leaves idle (the MIP seed it runs
    beside keeps its core), stopped early by ``cancel`` once it is no longer wanted (a plan
    turned up)."""

    def __init__(self, mission: Mission, *, time_limit: float, facets: int = 16,
                 seed: int = 0) -> None:
        self._cancelled = threading.Event()
        self._pool = ThreadPoolExecutor(1)

        def run() -> UpperBound | None:
            _yield_the_cpu()
            return milp_bound(mission, time_limit=time_limit, facets=facets, seed=seed,
                              stop=self._cancelled.is_set)

        self._future = self._pool.submit(run)

    def cancel(self) -> None:
        self._cancelled.set()

    def result(self) -> UpperBound | None:
        """The bound (waiting for it); None where the MILP bound does not apply."""
        try:
            return self._future.result()
        finally:
            self._pool.shutdown()


def _yield_the_cpu() -> None:
    """Lower this thread's CPU priority to the least (nice 19; a no-op where threads have no
    priority of their own)."""
    with contextlib.suppress(AttributeError, OSError):
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), 19)
