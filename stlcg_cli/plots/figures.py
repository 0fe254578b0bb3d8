"""Render a plan (trajectories, regions, robustness over time) or a bench folder to a PNG."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SpecError
from .regions import spheres


def _pyplot() -> Any:
    try:
        import matplotlib
    except ImportError:
        raise SpecError("plots need matplotlib: pip install 'stlplan[plot]'") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, path: Path) -> None:
    """Save atomically with ``io.write_atomic`` (a temporary file beside the target, then a
    rename; never over a device or FIFO)."""
    from ..io import write_atomic

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110, bbox_inches="tight")
    write_atomic(path, buffer.getvalue())


def plot_plan(plan_path: str | Path, output: str | Path) -> None:
    """Trajectory at the nominal and the worst chi, the spec's simple regions, the robustness
    of each named formula over time, and speed against distance when the mission has r, v."""
    import jax
    import jax.numpy as jnp

    from ..judging import load_plan
    from ..mission.simulate import formula_fn, rollout_fn, table_names
    from ..mission.spaces import exogenous_space

    plt = _pyplot()
    loaded = load_plan(plan_path)
    mission = loaded.mission
    space = exogenous_space(mission)
    theta = {k: jnp.asarray(v) for k, v in loaded.theta.items()}
    rollout = jax.jit(rollout_fn(mission))
    names = table_names(mission)
    runs = {"nominal": rollout(theta, jnp.asarray(space.nominal))}
    if loaded.worst_chi is not None:  # a plan file written by hand may have none
        runs["worst case"] = rollout(theta, jnp.asarray(loaded.worst_chi))
    formulas = dict(mission.formulas) or {"spec": mission.spec}
    traces = {label: {n: np.asarray(jax.jit(formula_fn(mission, f, at="all"))(r.table))
                      for n, f in formulas.items()} for label, r in runs.items()}
    if mission.agents:
        _plot_fleet(plt, mission, names, runs, traces, Path(output))
        return
    states = list(mission.model.states)
    pos: list[str] = [s for s in ("px", "py", "pz") if s in states] or [
        s for s in ("x", "y") if s in states]
    regions = spheres(mission.spec, dict(mission.signals), set(pos))
    time = np.arange(mission.steps + 1) * mission.dt
    has_rv = "r" in mission.signals and "v" in mission.signals
    panels = (2 if len(pos) >= 3 else 1 if len(pos) >= 2 else 0) + 1 + int(has_rv)
    fig = plt.figure(figsize=(5 * panels, 4.5))
    index = 1
    colours = {"nominal": "tab:blue", "worst case": "tab:red"}
    if len(pos) >= 3:
        ax = fig.add_subplot(1, panels, index, projection="3d")
        index += 1
        for label, r in runs.items():
            xyz = np.asarray(r.states)[:, [states.index(p) for p in pos[:3]]]
            ax.plot(*xyz.T, color=colours[label], label=label)
        ax.set_xlabel(pos[0]), ax.set_ylabel(pos[1]), ax.set_zlabel(pos[2])
        ax.set_title(f"{mission.name}: trajectory")
        ax.legend()
    if len(pos) >= 2:
        ax = fig.add_subplot(1, panels, index)
        index += 1
        for label, r in runs.items():
            xy = np.asarray(r.states)[:, [states.index(p) for p in pos[:2]]]
            ax.plot(*xy.T, color=colours[label], label=label)
            ax.plot(*xy[0], "o", color=colours[label])
        for sphere in regions:
            if sphere.states[:2] == tuple(pos[:2]):
                ax.add_patch(plt.Circle(sphere.centre[:2], sphere.radius, fill=False,
                                        linestyle="--", color="grey"))
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(pos[0]), ax.set_ylabel(pos[1])
        ax.set_title(f"{pos[0]}-{pos[1]} projection (dashed: spec regions)")
        ax.legend()
    ax = fig.add_subplot(1, panels, index)
    index += 1
    _draw_robustness(ax, time, traces, colours)
    if has_rv:
        ax = fig.add_subplot(1, panels, index)
        for label, r in runs.items():
            table = np.asarray(r.table)
            ax.plot(table[:, names.index("r")], table[:, names.index("v")],
                    color=colours[label], label=label)
        ax.set_xscale("symlog", linthresh=0.1)
        ax.set_xlabel("r (distance)"), ax.set_ylabel("v (speed)")
        ax.set_title("speed against distance")
        ax.legend()
    _save(fig, Path(output))
    plt.close(fig)


def _draw_robustness(ax: Any, time: np.ndarray, traces: dict[str, dict[str, np.ndarray]],
                     colours: dict[str, str]) -> None:
    """Each formula's robustness from every t, nominal solid and worst case dashed."""
    for label, per_formula in traces.items():
        for n, values in per_formula.items():
            ax.plot(time, np.clip(values, -1e6, 1e6), color=colours[label],
                    linestyle="-" if label == "nominal" else "--", label=f"{n} ({label})")
    ax.axhline(0.0, color="black", linewidth=0.8)
    ax.set_xlabel("t (s)"), ax.set_ylabel("robustness from t")
    ax.set_title("robustness of each formula")
    ax.legend(fontsize=7)


def _plot_fleet(plt: Any, mission: Any, names: list[str], runs: dict[str, Any],
                traces: dict[str, dict[str, np.ndarray]], output: Path) -> None:
    """A fleet's plan: every agent's trajectory in one plane, then each formula's robustness."""
    from .fleet import draw_fleet, plane

    has_plane = plane(mission) is not None
    panels = 1 + int(has_plane)
    fig = plt.figure(figsize=(6 * panels, 5))
    if has_plane:
        draw_fleet(fig.add_subplot(1, panels, 1), plt, mission, names,
                   {label: np.asarray(r.table) for label, r in runs.items()})
    ax = fig.add_subplot(1, panels, panels)
    time = np.arange(mission.steps + 1) * mission.dt
    colours = {"nominal": "tab:blue", "worst case": "tab:red"}
    _draw_robustness(ax, time, traces, colours)
    _save(fig, output)
    plt.close(fig)


def plot_bench(folder: str | Path, output: str | Path) -> None:
    """Per mission, the paper's two panels: worst-case robustness and planning time per method."""
    from ..bench.trials import group_rows, mission_labels, read_rows
    from ..limits import PLOT_METHODS, PLOT_MISSIONS

    rows = read_rows(Path(folder) / "results.jsonl")  # each row checked
    if not rows:
        raise SpecError(f"{folder} holds no benchmark rows (results.jsonl)")
    labels = mission_labels(rows)
    by_mission: dict[str, dict[str, list[dict[str, Any]]]] = {}
    for (key, method), group in group_rows(rows).items():
        by_mission.setdefault(key, {})[method] = group
    if len(by_mission) > PLOT_MISSIONS:
        raise SpecError(f"{folder} holds {len(by_mission):,} missions; a bench figure shows at "
                        f"most {PLOT_MISSIONS} (the limit PLOT_MISSIONS): plot a folder of "
                        "fewer missions")
    widest = max(len(methods) for methods in by_mission.values())
    if widest > PLOT_METHODS:
        raise SpecError(f"{folder} holds {widest:,} methods for one mission; a bench figure "
                        f"shows at most {PLOT_METHODS} (the limit PLOT_METHODS)")
    plt = _pyplot()
    fig, axes = plt.subplots(len(by_mission), 2, figsize=(10, 3.8 * len(by_mission)),
                             squeeze=False)
    rng = np.random.default_rng(0)
    for i, (mission, groups) in enumerate(by_mission.items()):
        methods = list(groups)
        for j, (field, title) in enumerate((("judge_rho", "worst-case robustness (judge)"),
                                            ("wall_s", "planning time (s)"))):
            ax = axes[i][j]
            data = [[float(r[field]) for r in groups[m]] for m in methods]
            ax.boxplot(data, showfliers=False)
            ax.set_xticks(range(1, len(methods) + 1), methods)
            for k, values in enumerate(data, 1):
                ax.plot(k + rng.uniform(-0.12, 0.12, len(values)), values, ".", alpha=0.6)
            if field == "judge_rho":
                ax.axhline(0.0, color="red", linewidth=0.8)
            ax.set_title(f"{labels[mission]}: {title}")
    fig.tight_layout()
    _save(fig, Path(output))
    plt.close(fig)


def plot(target: str | Path, output: str | Path) -> str:
    """A plan file or a bench folder to a PNG; returns which kind it was."""
    target = Path(target)
    if target.is_dir():
        plot_bench(target, output)
        return "bench"
    if not target.exists():
        raise SpecError(f"no such plan file or bench folder: {target}")
    plot_plan(target, output)
    return "plan"
