"""Resampling a trace with non-uniform timestamps onto a uniform grid.

STL robustness is defined on samples ``t_i = t_0 + i * dt``; a recorded trace whose ``t``
column is not uniformly spaced is first carried onto such a grid, by one of two stated rules:

- ``previous`` (zero-order hold, the monitoring convention): the value at a grid time is the
  last sample at or before it (within floating-point tolerance of the time stamps);
- ``linear``: linear interpolation between the samples on either side.

The grid starts at the first time stamp and steps by ``dt`` (by default the median spacing of
the time stamps) up to the last time stamp; the trace's own ``t`` column becomes the grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import SpecError
from .limits import RESAMPLE_SAMPLES, check_batch
from .traces import Trace

RULES = ("previous", "linear")


@dataclass(frozen=True)
class Resampled:
    """A trace carried onto a uniform grid, with what was done to it."""

    trace: Trace
    rule: str
    dt: float
    samples_in: int

    def as_dict(self) -> dict[str, object]:
        """Plain JSON data describing the resampling."""
        return {"rule": self.rule, "dt": self.dt, "samples_in": self.samples_in,
                "samples_out": self.trace.n_samples}


def median_step(t: np.ndarray) -> float:
    """The median spacing of increasing time stamps."""
    return float(np.median(np.diff(t)))


def uniform_grid(t0: float, t_end: float, dt: float) -> np.ndarray:
    """t0, t0 + dt, ... up to t_end (included when it falls on the grid within 1e-9 steps)."""
    count = math.floor((t_end - t0) / dt + 1e-9) + 1
    return t0 + dt * np.arange(count, dtype=float)


def resample_trace(trace: Trace, rule: str, dt: float | None = None) -> Resampled:
    """The trace's signals on a uniform grid of step ``dt`` (default: the median spacing).

    SpecError (exit 2) when the trace has no ``t`` column, fewer than two samples, or when
    ``dt`` or the rule is not usable.
    """
    if rule not in RULES:
        raise SpecError(f"unknown resampling rule '{rule}'; choose one of {', '.join(RULES)}")
    if "t" not in trace.signals:
        raise SpecError(f"{trace.source} has no t column: there are no time stamps to "
                        "resample from", source=None)
    t = np.asarray(trace.signals["t"], dtype=float)
    if t.shape[0] < 2:
        raise SpecError(f"{trace.source} has a single sample: there is nothing to resample")
    if np.any(np.diff(t) <= 0):  # the reader already refuses this; a Trace built by hand may not
        raise SpecError(f"the t column of {trace.source} must increase from row to row")
    step = median_step(t) if dt is None else float(dt)
    if not (step > 0 and math.isfinite(step)):
        raise SpecError(f"the resampling step must be a positive number of seconds, got {step}")
    count = (float(t[-1]) - float(t[0])) / step + 1  # inf for a subnormal step
    if not count <= RESAMPLE_SAMPLES:
        raise SpecError(f"resampling {trace.source} at dt = {step:g} s would give {count:.3g} "
                        f"samples, above the limit of {RESAMPLE_SAMPLES:,} (RESAMPLE_SAMPLES); "
                        "give a larger --dt")
    names = [n for n in trace.signals if n != "t"]
    check_batch(int(count), 1, len(names) + 1, f"resampling {trace.source}")
    grid = uniform_grid(float(t[0]), float(t[-1]), step)
    names = [n for n in trace.signals if n != "t"]
    table = np.stack([np.asarray(trace.signals[n], dtype=float) for n in names]) if names \
        else np.zeros((0, t.shape[0]))
    if rule == "previous":
        tol = 1e-9 * max(1.0, float(np.max(np.abs(t))))
        index = np.searchsorted(t, grid + tol, side="right") - 1
        values = table[:, np.clip(index, 0, t.shape[0] - 1)]
    else:
        values = np.stack([np.interp(grid, t, row) for row in table]) if names \
            else np.zeros((0, grid.shape[0]))
    signals = {"t": grid, **{n: values[i] for i, n in enumerate(names)}}
    ordered = {n: signals[n] for n in trace.signals}
    return Resampled(Trace(ordered, step, trace.source), rule, step, int(t.shape[0]))
