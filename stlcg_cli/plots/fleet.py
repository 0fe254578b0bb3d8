"""The trajectories of a fleet's agents in one plane, one colour per agent, over its regions."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..mission.model import Mission
from ..stl.regions import BallRegion, BoxRegion, PolygonRegion

#: Agents drawn with a legend entry each; a larger fleet labels its agents at their starts.
LEGEND_AGENTS = 10


def plane(mission: Mission) -> tuple[str, str] | None:
    """The two position quantities the agents share (their first two), or None."""
    positions = [a.position[:2] for a in mission.agents.values()]
    if not positions or any(len(p) < 2 for p in positions):
        return None
    first = positions[0]
    return (first[0], first[1]) if all(p == first for p in positions) else None


def draw_fleet(ax: Any, plt: Any, mission: Mission, columns: Sequence[str],
               tables: Mapping[str, np.ndarray]) -> None:
    """Every agent's trajectory in the agents' plane: nominal solid, worst case dashed
    (``tables``: label -> (T + 1, columns) signal table), start dots, the mission's regions
    that lie in that plane grey."""
    axes = plane(mission)
    if axes is None:
        return
    x_name, y_name = axes
    for region in mission.regions.values():
        _draw_region(ax, plt, region, axes)
    colours = plt.get_cmap("tab10" if len(mission.agents) <= 10 else "tab20")
    styles = {"nominal": "-", "worst case": "--"}
    for i, agent in enumerate(mission.agents.values()):
        colour = colours(i % colours.N)
        x = columns.index(f"{agent.name}.{x_name}")
        y = columns.index(f"{agent.name}.{y_name}")
        for label, table in tables.items():
            legend = agent.name if label == "nominal" and len(mission.agents) <= LEGEND_AGENTS \
                else None
            ax.plot(table[:, x], table[:, y], styles.get(label, ":"), color=colour,
                    label=legend, linewidth=1.2)
        start = next(iter(tables.values()))
        ax.plot(start[0, x], start[0, y], "o", color=colour, markersize=4)
        if len(mission.agents) > LEGEND_AGENTS:
            ax.annotate(agent.name, (start[0, x], start[0, y]), fontsize=6, color=colour)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(x_name), ax.set_ylabel(y_name)
    ax.set_title(f"{mission.name}: {len(mission.agents)} agents (solid nominal, dashed worst "
                 "case)", fontsize=9)
    if len(mission.agents) <= LEGEND_AGENTS:
        ax.legend(fontsize=7)


def _draw_region(ax: Any, plt: Any, region: object, axes: tuple[str, str]) -> None:
    """A box, ball or polygon over exactly the plane's two quantities (others are not drawn)."""
    style = {"fill": True, "alpha": 0.25, "color": "grey", "linewidth": 0.8}
    if isinstance(region, BoxRegion) and set(region.names) == set(axes):
        sides = {name: (lo, hi) for name, lo, hi in region.bounds}
        (x0, x1), (y0, y1) = sides[axes[0]], sides[axes[1]]
        ax.add_patch(plt.Rectangle((x0, y0), x1 - x0, y1 - y0, **style))
    elif isinstance(region, BallRegion) and set(region.names) == set(axes):
        centre = dict(region.center)
        ax.add_patch(plt.Circle((centre[axes[0]], centre[axes[1]]), region.radius, **style))
    elif isinstance(region, PolygonRegion) and tuple(region.over) in (axes, axes[::-1]):
        vertices = np.asarray(region.vertices, float)
        if tuple(region.over) != axes:
            vertices = vertices[:, ::-1]
        ax.add_patch(plt.Polygon(vertices, closed=True, **style))
