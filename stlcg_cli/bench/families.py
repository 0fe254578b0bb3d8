"""Families of planning missions: stlpy's 2-D benchmarks as generators over seed, horizon, size.

The suite in ``specs/benchmarks/`` holds one instance of each stlpy scenario. A family makes
as many as wanted, with the suite's conventions: a planar double integrator with the exact
zero-order hold at dt = 1 s, the arena and speed bounds as hard constraints, |u| <= 0.5 per
axis as the open-loop design's box, an uncertain start of +-0.05 m per axis (+-0.01 m for
stepping stones, whose stones leave little room) and small quadratic costs.

What a seed draws (NumPy's legacy ``RandomState(seed)``, as stlpy's generators use):

* ``multi-target``: the layout, exactly as stlpy's ``RandomMultitarget`` (one obstacle of
  2 x 2 m, then ``size`` groups of two 1 x 1 m targets); the start is stlpy's (5, 2). Seed 0,
  size 5, horizon 25 is ``specs/benchmarks/multi-target.yaml``.
* ``stepping-stones``: the layout, exactly as stlpy's ``SteppingStones`` (``size`` stones of
  1 x 1 m, the last one the target); the start is stlpy's (2.0, 1.3) moved to the centre of
  the nearest stone, so that the instance is not infeasible at t = 0.
* ``narrow-passage``, ``either-or``, ``door-puzzle``: stlpy's fixed layouts (the door puzzle
  with ``size`` key/door pairs, 1 to 4); the seed draws the start uniformly in the free part
  of the arena's bounding box (it may fall inside an obstacle: no plan exists then).
* ``fleet-goals``: a fleet of ``size`` agents (1 to 32), each one such double integrator,
  each to reach its own goal disc while every pair keeps 0.5 m apart; the seed draws the
  starts and the goals in the arena, at least 1 m from each other (not stlpy's: seed None is
  seed 0).

Such instances need not admit a plan at all: a start inside an obstacle, stones that do not
connect, a goal out of reach within the horizon. The planner is expected to say so
(``status: infeasible``) rather than search forever; a bench over a family reports which
instances were proven feasible or infeasible.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SpecError, did_you_mean

#: (name, (x_lo, x_hi, y_lo, y_hi)) of an axis-aligned box, as stlpy writes its rectangles.
Box = tuple[str, tuple[float, float, float, float]]


@dataclass(frozen=True)
class Family:
    """One generator: its defaults and the limits of its parameters."""

    name: str
    summary: str
    horizon: int  # stlpy example's T (steps of 1 s)
    size: int | None  # the default size (None: the family has no size)
    size_range: tuple[int, int] | None  # inclusive
    size_meaning: str


FAMILIES: dict[str, Family] = {
    f.name: f
    for f in (
        Family("multi-target", "one target of each group, one obstacle (stlpy layout seed)",
               25, 5, (1, 10), "target groups (two targets each)"),
        Family("stepping-stones", "always on some stone, reach the last (stlpy layout seed)",
               15, 15, (2, 40), "stones"),
        Family("narrow-passage", "one of two goals through a 0.5 m gap (random start)",
               25, None, None, ""),
        Family("either-or", "dwell 5 s in one of two targets, then the goal (random start)",
               20, None, None, ""),
        Family("door-puzzle", "keys before doors, then the goal (random start)",
               25, 2, (1, 4), "key/door pairs"),
        Family("fleet-goals", "N agents, each to its own goal, 0.5 m apart (random layout)",
               20, 4, (1, 32), "agents"),
    )
}

#: The longest horizon a family makes (steps of 1 s).
MAX_HORIZON = 1000
#: The largest seed (NumPy's legacy seeding takes 32 bits).
MAX_SEED = 2**32 - 1


def family_names() -> list[str]:
    return list(FAMILIES)


def family(name: str) -> Family:
    """The family called ``name`` (SpecError with a suggestion otherwise)."""
    try:
        return FAMILIES[name]
    except KeyError:
        raise SpecError(f"unknown family '{name}'{did_you_mean(name, list(FAMILIES))}; known: "
                        f"{', '.join(FAMILIES)}") from None


def check_parameters(name: str, seed: int | None, horizon: int | None,
                     size: int | None) -> Family:
    """The family, after checking seed, horizon and size against its limits (SpecError)."""
    fam = family(name)
    if seed is not None and not 0 <= seed <= MAX_SEED:
        raise SpecError(f"a family seed must lie in [0, {MAX_SEED}], got {seed}")
    if horizon is not None and not fam.horizon // 5 <= horizon <= MAX_HORIZON:
        raise SpecError(f"family {name}: the horizon must lie in [{fam.horizon // 5}, "
                        f"{MAX_HORIZON}] steps, got {horizon}")
    if size is not None:
        if fam.size_range is None:
            raise SpecError(f"family {name} has no size")
        lo, hi = fam.size_range
        if not lo <= size <= hi:
            raise SpecError(f"family {name}: the size ({fam.size_meaning}) must lie in "
                            f"[{lo}, {hi}], got {size}")
    return fam


def instance_name(name: str, seed: int | None, horizon: int | None = None,
                  size: int | None = None) -> str:
    """The mission name of an instance, e.g. ``narrow-passage-T50-s7`` (``-stlpy`` for the
    seed None: stlpy's own example)."""
    fam = family(name)
    parts = [name, f"T{horizon or fam.horizon}"]
    if fam.size is not None:
        parts.append(f"n{size or fam.size}")
    parts.append("stlpy" if seed is None else f"s{seed}")
    return "-".join(parts)


#: What seed None (stlpy's own example) stands for: the layout seed, and the start of the
#: families whose seed draws the start.
STLPY_EXAMPLES: dict[str, tuple[int, tuple[float, float] | None]] = {
    "multi-target": (0, None), "stepping-stones": (1, (2.0, 1.3)),
    "narrow-passage": (0, (3.0, 3.6)), "either-or": (0, (2.0, 2.0)),
    "door-puzzle": (0, (6.0, 1.0)),
    "fleet-goals": (0, None),
}


def generate(name: str, seed: int | None, horizon: int | None = None,
             size: int | None = None) -> str:
    """The mission file (YAML text) of one instance of the family ``name``; seed None is
    stlpy's own example (its layout seed and start) at this horizon and size."""
    fam = check_parameters(name, seed, horizon, size)
    T = int(horizon or fam.horizon)
    n = size if size is not None else fam.size
    layout_seed, start = STLPY_EXAMPLES[name] if seed is None else (seed, None)
    rng = np.random.RandomState(layout_seed)
    title = instance_name(name, seed, horizon, size)
    label = "stlpy's example" if seed is None else f"seed {seed}"
    if name == "multi-target":
        return _multi_target(title, rng, T, int(n or 5), label)
    if name == "stepping-stones":
        return _stepping_stones(title, rng, T, int(n or 15), label, start)
    if name == "narrow-passage":
        return _narrow_passage(title, rng, T, label, start)
    if name == "either-or":
        return _either_or(title, rng, T, label, start)
    if name == "fleet-goals":
        return _fleet_goals(title, rng, T, int(n or 4), label)
    return _door_puzzle(title, rng, T, int(n or 2), label, start)


# ---------------------------------------------------------------------------- the families
def _multi_target(title: str, rng: np.random.RandomState, T: int, groups: int,
                  label: str) -> str:
    x, y = rng.uniform(0, 9), rng.uniform(0, 9)  # stlpy: obstacles first, then the targets
    obstacle: Box = ("obstacle", (x, x + 2, y, y + 2))
    targets: list[list[Box]] = []
    for i in range(groups):
        group: list[Box] = []
        for j in range(2):
            x, y = rng.uniform(0, 9), rng.uniform(0, 9)
            group.append((f"t{i + 1}{'ab'[j]}", (x, x + 1, y, y + 1)))
        targets.append(group)
    listing = ", ".join("[" + ", ".join(b[0] for b in g) + "]" for g in targets)
    return _mission(
        title,
        f"stlpy random multi-target, layout of {label}: one target of each of {groups} "
        f"groups, one obstacle, T = {T}",
        T,
        [obstacle, *(b for g in targets for b in g)],
        [f"  target_groups: [{listing}]"],
        {"visit_all_groups": "forall g in target_groups: exists t in g: F inside(t)",
         "avoid": "G outside(obstacle)"},
        (5.0, 2.0), 0.05, speed=1.0, arena=(10, 10), weight=1e-3,
    )


def _stepping_stones(title: str, rng: np.random.RandomState, T: int, count: int,
                     label: str, start: tuple[float, float] | None) -> str:
    stones: list[Box] = []
    for i in range(count):
        x, y = rng.uniform(0, 9), rng.uniform(0, 9)
        stones.append((f"s{i + 1}", (x, x + 1, y, y + 1)))
    centres = [((b[0] + b[1]) / 2, (b[2] + b[3]) / 2) for _, b in stones]
    nearest = min(range(count), key=lambda i: math.hypot(centres[i][0] - 2.0,
                                                         centres[i][1] - 1.3))
    listing = ", ".join(b[0] for b in stones)
    where = f"the start is the centre of stone {stones[nearest][0]}"
    if start is not None:
        where = f"stlpy's start ({start[0]:g}, {start[1]:g})"
    return _mission(
        title,
        f"stlpy stepping stones, layout of {label}: always on one of {count} stones, reach "
        f"the last, T = {T}; {where}",
        T,
        stones,
        [f"  stones: [{listing}]"],
        {"on_stones": "G (exists s in stones: inside(s))",
         "reach": f"F inside({stones[-1][0]})"},
        start or centres[nearest], 0.01, speed=1.0, arena=(10, 10), weight=1e-4,
    )


NARROW_OBSTACLES: list[Box] = [("o1", (2, 5, 4, 6)), ("o2", (5.5, 9, 3.8, 5.7)),
                               ("o3", (4.6, 8, 0.5, 3.5)), ("o4", (2.2, 4.4, 6.4, 11))]
NARROW_GOALS: list[Box] = [("g1", (7, 8, 8, 9)), ("g2", (9.5, 10.5, 1.5, 2.5))]


def _narrow_passage(title: str, rng: np.random.RandomState, T: int, label: str,
                    start: tuple[float, float] | None) -> str:
    start = start or _draw_start(rng, (0.5, 9.5), (0.5, 9.5))
    return _mission(
        title,
        f"stlpy narrow passage, start of {label}: one of two goals, four "
        f"obstacles, T = {T}",
        T,
        [*NARROW_OBSTACLES, *NARROW_GOALS],
        ["  obstacles: [o1, o2, o3, o4]", "  goals: [g1, g2]"],
        {"reach": "F (exists g in goals: inside(g))",
         "avoid": "G (forall o in obstacles: outside(o))"},
        start, 0.05, speed=1.0, arena=(10, 10), weight=1e-3,
    )


def _either_or(title: str, rng: np.random.RandomState, T: int, label: str,
               start: tuple[float, float] | None) -> str:
    start = start or _draw_start(rng, (0.5, 9.5), (0.5, 9.5))
    dwell = 5
    boxes: list[Box] = [("goal", (7, 8, 8, 9)), ("target_one", (1, 2, 6, 7)),
                        ("target_two", (7, 8, 4.5, 5.5)), ("obstacle", (3, 5, 4, 6))]
    return _mission(
        title,
        f"stlpy either-or, start of {label}: dwell {dwell} s in one of two "
        f"targets, reach the goal, avoid the obstacle, T = {T}",
        T,
        boxes,
        ["  targets: [target_one, target_two]"],
        {"visit": f"F[0, {T - dwell}] (exists t in targets: G[0, {dwell}] inside(t))",
         "reach": "F inside(goal)",
         "avoid": "G outside(obstacle)"},
        start, 0.05, speed=1.0, arena=(10, 10), weight=1e-3,
    )


DOOR_OBSTACLES: list[Box] = [
    ("obs1", (8, 15.01, -0.01, 4)), ("obs2", (8, 15.01, 6, 10.01)),
    ("obs3", (3.5, 5, -0.01, 2.5)), ("obs4", (-0.01, 2.5, 4, 6)),
    ("obs5", (3.5, 5, 7.5, 10.01)),
]
DOORS: list[Box] = [("door1", (12.8, 14, 3.99, 6.01)), ("door2", (11.5, 12.7, 3.99, 6.01)),
                    ("door3", (10.2, 11.4, 3.99, 6.01)), ("door4", (8.9, 10.1, 3.99, 6.01))]
KEYS: list[Box] = [("key1", (1, 2, 1, 2)), ("key2", (1, 2, 8, 9)), ("key3", (6, 7, 8, 9)),
                   ("key4", (6, 7, 1, 2))]


def _door_puzzle(title: str, rng: np.random.RandomState, T: int, pairs: int,
                 label: str, start: tuple[float, float] | None) -> str:
    start = start or _draw_start(rng, (0.5, 7.5), (0.5, 9.5))  # the room left of the doors
    doors, keys = DOORS[:pairs], KEYS[:pairs]
    return _mission(
        title,
        f"stlpy door puzzle, {pairs} key/door pairs, start of {label}: every key "
        f"before its door, then the goal; five obstacles, T = {T}",
        T,
        [("goal", (14.1, 14.9, 4.1, 5.9)), *DOOR_OBSTACLES, *doors, *keys],
        ["  obstacles: [obs1, obs2, obs3, obs4, obs5]",
         f"  doors: [{', '.join(d[0] for d in doors)}]",
         f"  keys: [{', '.join(k[0] for k in keys)}]"],
        {"keys_first": "forall (d, k) in zip(doors, keys): outside(d) U inside(k)",
         "reach": "F inside(goal)",
         "avoid": "G (forall o in obstacles: outside(o))"},
        start, 0.05, speed=2.0, arena=(15, 10), weight=1e-4,
    )


#: The fleet family's separation (m), goal radius (m) and least spacing of starts and goals.
FLEET_SEPARATION, FLEET_GOAL_RADIUS, FLEET_SPACING = 0.5, 0.4, 1.0


def _fleet_goals(title: str, rng: np.random.RandomState, T: int, count: int,
                 label: str) -> str:
    starts = _spread(rng, count)
    goals = _spread(rng, count)
    description = (f"{count} double integrators, each to its own goal disc, every pair "
                   f"{FLEET_SEPARATION:g} m apart, layout of {label}, T = {T}")
    weight = 1e-3
    lines = [
        "# yaml-language-server: $schema=../../stlcg_cli/schemas/mission.schema.json",
        "#",
        f"# Generated by stlplan's family generator (stlcg_cli.bench.families): {description}.",
        "# Conventions of specs/benchmarks/, per agent: exact zero-order hold at dt = 1 s, arena",
        "# and speed bounds as hard constraints, |u| <= 0.5, a +-0.05 m start box.",
        f"name: {title}",
        f"description: {_quote(description)}",
        "",
        f"time: {{horizon: {float(T)}, dt: 1.0}}",
        "",
        "agents:",
    ]
    for i, (px, py) in enumerate(starts, 1):
        box = (f"exogenous: {{initial_state: {{px: [{_num(px - 0.05)}, {_num(px + 0.05)}], "
               f"py: [{_num(py - 0.05)}, {_num(py + 0.05)}]}}}}")
        if i > 1:
            lines.append(f"  r{i}: {{<<: *robot, {box}}}")
            continue
        lines += [
            "  r1: &robot",
            "    dynamics: {model: double-integrator-2d, params: {mass: 1.0}}",
            "    initial_state: {vx: 0, vy: 0}",
            "    design: {kind: open-loop, input_bounds: {ux: [-0.5, 0.5], uy: [-0.5, 0.5]}}",
            f"    {box}",
            "    constraints:",
            "      arena_x: {expr: px, bounds: [0, 10]}",
            "      arena_y: {expr: py, bounds: [0, 10]}",
            "      speed_x: {expr: vx, bounds: [-1, 1]}",
            "      speed_y: {expr: vy, bounds: [-1, 1]}",
            f"    cost: {{input_weights: {{ux: {weight:.1e}, uy: {weight:.1e}}}}}",
        ]
    lines += [
        "",
        "regions:",
        *(f"  g{i}: {{ball: {{center: {{px: {_num(x)}, py: {_num(y)}}}, "
          f"radius: {FLEET_GOAL_RADIUS:g}}}}}" for i, (x, y) in enumerate(goals, 1)),
        "groups:",
        f"  robots: [{', '.join(f'r{i}' for i in range(1, count + 1))}]",
        f"  goals: [{', '.join(f'g{i}' for i in range(1, count + 1))}]",
        "",
        "formulas:",
        '  reach: "forall (a, g) in zip(robots, goals): F inside(g)"',
        f'  apart: "forall a, b in robots: G (dist(a, b) >= {FLEET_SEPARATION:g})"',
        'spec: "reach and apart"',
        "",
        "planner: {method: cg, smoothing: 30}",
    ]
    return "\n".join(lines) + "\n"


def _spread(rng: np.random.RandomState, count: int) -> list[tuple[float, float]]:
    """``count`` points drawn uniformly in [1, 9]^2, each at least FLEET_SPACING from the
    others (a point too close is drawn again), rounded to centimetres."""
    points: list[tuple[float, float]] = []
    while len(points) < count:
        x, y = round(float(rng.uniform(1, 9)), 2), round(float(rng.uniform(1, 9)), 2)
        if all(math.hypot(x - a, y - b) >= FLEET_SPACING for a, b in points):
            points.append((x, y))
    return points


# ---------------------------------------------------------------------------- the file
def _draw_start(rng: np.random.RandomState, xs: tuple[float, float],
                ys: tuple[float, float]) -> tuple[float, float]:
    """A start drawn uniformly in xs x ys, rounded to centimetres."""
    return (round(float(rng.uniform(*xs)), 2), round(float(rng.uniform(*ys)), 2))


def _mission(title: str, description: str, T: int, boxes: Sequence[Box],
             groups: Sequence[str], formulas: dict[str, str], start: tuple[float, float],
             half: float, *, speed: float, arena: tuple[float, float], weight: float) -> str:
    px, py = start
    lines = [
        "# yaml-language-server: $schema=../../stlcg_cli/schemas/mission.schema.json",
        "#",
        f"# Generated by stlplan's family generator (stlcg_cli.bench.families): {description}.",
        "# Conventions of specs/benchmarks/: exact zero-order hold at dt = 1 s, arena and speed",
        "# bounds as hard constraints, |u| <= 0.5, an uncertain start box.",
        f"name: {title}",
        f"description: {_quote(description)}",
        "",
        "dynamics: {model: double-integrator-2d, params: {mass: 1.0}}",
        f"time: {{horizon: {float(T)}, dt: 1.0}}",
        "",
        "regions:",
        *(f"  {name}: {{box: {{px: [{_num(b[0])}, {_num(b[1])}], "
          f"py: [{_num(b[2])}, {_num(b[3])}]}}}}" for name, b in boxes),
        "groups:",
        *groups,
        "",
        "formulas:",
        *(f"  {key}: {_quote(text)}" for key, text in formulas.items()),
        f"spec: {_quote(' and '.join(formulas))}",
        "",
        "constraints:",
        f"  arena_x: {{expr: px, bounds: [0, {arena[0]:g}]}}",
        f"  arena_y: {{expr: py, bounds: [0, {arena[1]:g}]}}",
        f"  speed_x: {{expr: vx, bounds: [-{speed:g}, {speed:g}]}}",
        f"  speed_y: {{expr: vy, bounds: [-{speed:g}, {speed:g}]}}",
        "",
        "initial_state: {vx: 0, vy: 0}",
        "design:",
        "  kind: open-loop",
        "  input_bounds: {ux: [-0.5, 0.5], uy: [-0.5, 0.5]}",
        "",
        "exogenous:",
        f"  initial_state: {{px: [{_num(px - half)}, {_num(px + half)}], "
        f"py: [{_num(py - half)}, {_num(py + half)}]}}",
        "",
        "cost:",
        f"  state_weights: {{vx: {weight:.1e}, vy: {weight:.1e}}}",
        f"  input_weights: {{ux: {weight:.1e}, uy: {weight:.1e}}}",
        "",
        "planner: {method: cg, smoothing: 100}",
    ]
    return "\n".join(lines) + "\n"


def _num(value: float) -> str:
    """A coordinate to 4 decimals (as the suite's stlpy transcriptions), without trailing 0s."""
    text = f"{float(value):.4f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


# ---------------------------------------------------------------------------- benches
def write_instances(folder: Path, name: str, seeds: Sequence[int], horizon: int | None = None,
                    size: int | None = None) -> list[Path]:
    """The mission files of the family's instances, written into ``folder`` (created): one
    ``<instance name>.yaml`` each, rewritten only if its text differs."""
    from ..io import write_atomic

    check_parameters(name, None, horizon, size)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for seed in seeds:
        check_parameters(name, seed, horizon, size)
        path = folder / f"{instance_name(name, seed, horizon, size)}.yaml"
        text = generate(name, seed, horizon, size)
        if not (path.is_file() and path.read_text(encoding="utf-8") == text):
            write_atomic(path, text)
        paths.append(path)
    return paths


def label(rows: Sequence[Mapping[str, Any]]) -> str:
    """An instance's label from its trials: feasible (a plan the judge found robust and, if
    certification ran, certified: a robust plan exists), infeasible (a bound proved that none
    exists) or unknown (neither was shown)."""
    for row in rows:
        if row.get("success") and row.get("certified") in (None, "certified"):
            return "feasible"
    if any(row.get("status") == "infeasible" for row in rows):
        return "infeasible"
    return "unknown"


def family_summary(rows: Sequence[Mapping[str, Any]], families: Mapping[str, str]) -> str:
    """Per family (``families``: mission name -> family label), over these trials: how many
    instances got a robust (and, if certified, certified) plan, how many were proven
    infeasible, how many neither, and the median and worst plan wall time (all trials, and
    the trials that proved infeasibility)."""
    groups: dict[str, dict[str, list[Mapping[str, Any]]]] = {}
    for row in rows:
        fam = families.get(str(row["mission"]))
        if fam is not None:
            groups.setdefault(fam, {}).setdefault(str(row["mission"]), []).append(row)
    lines = ["| family | instances | robust plan | proven infeasible | neither "
             "| median wall (s) | worst wall (s) | worst wall, infeasible (s) |",
             "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for fam, instances in groups.items():
        labels = [label(r) for r in instances.values()]
        walls = [float(r["wall_s"]) for rs in instances.values() for r in rs]
        proof = [float(r["wall_s"]) for rs in instances.values() for r in rs
                 if r.get("status") == "infeasible"]
        lines.append(
            f"| {fam} | {len(labels)} | {labels.count('feasible')} "
            f"| {labels.count('infeasible')} | {labels.count('unknown')} "
            f"| {statistics.median(walls):.1f} | {max(walls):.1f} "
            f"| {f'{max(proof):.1f}' if proof else '-'} |")
    return "\n".join(lines) + "\n"
