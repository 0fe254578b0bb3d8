"""Resampling non-uniform traces: zero-order hold and linear rules against brute force."""

from __future__ import annotations

import numpy as np
import pytest

from stlcg_cli import SpecError
from stlcg_cli.resampling import median_step, resample_trace, uniform_grid
from stlcg_cli.traces import Trace, load_trace_csv


def brute_previous(t, x, grid):
    """The last sample at or before each grid time, by a plain loop."""
    out = []
    for g in grid:
        best = None
        for ti, xi in zip(t, x):
            if ti <= g + 1e-9:
                best = xi
        out.append(best)
    return np.array(out)


def brute_linear(t, x, grid):
    out = []
    for g in grid:
        for i in range(len(t) - 1):
            if t[i] <= g <= t[i + 1]:
                w = (g - t[i]) / (t[i + 1] - t[i])
                out.append((1 - w) * x[i] + w * x[i + 1])
                break
    return np.array(out)


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("rule", ["previous", "linear"])
def test_rules_match_brute_force_on_random_time_stamps(seed, rule):
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.05, 0.3, 40)) + rng.uniform(-1, 1)
    x = rng.normal(size=40)
    out = resample_trace(Trace({"t": t, "x": x}, None, "r.csv"), rule, 0.1)
    grid = out.trace.signals["t"]
    assert grid[0] == t[0] and grid[-1] <= t[-1] + 1e-9 and t[-1] - grid[-1] < 0.1
    np.testing.assert_allclose(np.diff(grid), 0.1, atol=1e-12)
    brute = brute_previous if rule == "previous" else brute_linear
    np.testing.assert_allclose(out.trace.signals["x"], brute(t, x, grid), atol=1e-12)
    assert out.trace.dt == 0.1 and out.samples_in == 40 and out.rule == rule


def test_zero_order_hold_keeps_a_sample_that_falls_on_the_grid():
    # 0.3 is 3 * 0.1 only up to rounding: the hold must still pick the sample stamped 0.3
    t = np.array([0.0, 0.1, 0.3, 0.35, 0.6])
    x = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    out = resample_trace(Trace({"t": t, "x": x}, None, "s"), "previous", 0.1).trace
    assert out.signals["x"].tolist() == [1.0, 2.0, 2.0, 3.0, 4.0, 4.0, 5.0]


def test_default_step_is_the_median_spacing_and_columns_keep_their_order():
    t = np.array([0.0, 0.5, 1.0, 1.2, 2.0, 2.5])
    trace = Trace({"y": np.arange(6.0), "t": t}, None, "s")
    out = resample_trace(trace, "linear")
    assert out.dt == median_step(t) == 0.5
    assert list(out.trace.signals) == ["y", "t"]
    np.testing.assert_allclose(out.trace.signals["t"], [0, 0.5, 1, 1.5, 2, 2.5])
    np.testing.assert_allclose(out.trace.signals["y"], [0, 1, 2, 3 + 0.3 / 0.8, 4, 5])


def test_uniform_grid_includes_the_end_when_it_is_on_the_grid():
    assert uniform_grid(0.0, 1.0, 0.1).shape == (11,)
    assert uniform_grid(0.0, 0.95, 0.1).shape == (10,)
    assert uniform_grid(2.0, 2.0, 0.1).tolist() == [2.0]


def test_a_uniform_trace_is_unchanged():
    t = 0.25 * np.arange(9)
    x = np.sin(t)
    for rule in ("previous", "linear"):
        out = resample_trace(Trace({"t": t, "x": x}, 0.25, "s"), rule).trace
        np.testing.assert_allclose(out.signals["x"], x, atol=1e-15)


def test_the_reader_leaves_non_uniform_time_to_the_resampler(tmp_path):
    path = tmp_path / "r.csv"
    path.write_text("t,x\n0,1\n0.1,2\n0.3,3\n0.4,4\n")
    with pytest.raises(SpecError) as info:
        load_trace_csv(path)
    assert info.value.line == 4 and "not uniformly spaced" in info.value.message
    data = load_trace_csv(path, uniform=False)
    assert data.dt is None
    assert resample_trace(data, "previous", 0.1).trace.signals["x"].tolist() == [1, 2, 2, 3, 4]
    # increasing time is still required
    path.write_text("t,x\n0,1\n0.2,2\n0.1,3\n")
    with pytest.raises(SpecError, match="must increase"):
        load_trace_csv(path, uniform=False)


@pytest.mark.parametrize(
    ("signals", "rule", "dt", "fragment"),
    [
        ({"x": np.zeros(3)}, "previous", None, "no t column"),
        ({"t": np.zeros(1), "x": np.zeros(1)}, "previous", None, "single sample"),
        ({"t": np.arange(3.0), "x": np.zeros(3)}, "cubic", None, "unknown resampling rule"),
        ({"t": np.arange(3.0), "x": np.zeros(3)}, "linear", -1.0, "positive"),
        # a grid too fine to allocate, too fine to count (1e300 steps) and a subnormal step
        ({"t": np.arange(3.0), "x": np.zeros(3)}, "linear", 1e-9, "RESAMPLE_SAMPLES"),
        ({"t": np.arange(3.0), "x": np.zeros(3)}, "previous", 1e-300, "RESAMPLE_SAMPLES"),
        ({"t": np.arange(3.0), "x": np.zeros(3)}, "previous", 5e-324, "RESAMPLE_SAMPLES"),
    ],
)
def test_bad_resampling_requests(signals, rule, dt, fragment):
    with pytest.raises(SpecError, match=fragment):
        resample_trace(Trace(signals, None, "s"), rule, dt)
