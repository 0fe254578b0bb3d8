"""Branch and bound over the chi box: a sound lower bound L and an attained upper bound U.

The box is split into sub-boxes kept in a priority queue ordered by their lower bound; each
round pops the worst ones, splits each in two along the dimension whose shrinking most raises
its bound (first-order estimate from the bound's gradient; the widest normalised side when the
gradient says nothing) and bounds all children in one vmapped, jitted call, which also
evaluates the exact robustness at every child's centre. U is the lowest exact robustness seen
(box centres, the box corners, a random sample and the falsifier's worst case), so
L <= min over the box of rho <= U holds throughout. A child never gets a lower bound below
its parent's (the parent's bound holds on it), so L never decreases; children whose bound is
at least U cannot hold the minimum and are dropped (their bound is remembered).

Verdicts: ``certified`` when L > 0, ``violated`` when U < 0 (the chi attaining U is the
counterexample), otherwise ``inconclusive``. The search stops as soon as the verdict is known,
or, with a positive ``tolerance``, once U - L <= tolerance (it goes on tightening after the
verdict); the box budget and the time limit stop it in any case.

The result types are in ``results`` (the verdicts and ``CertifyResult`` are re-exported here),
the programs compiled once per mission in ``programs``.
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from ..errors import SpecError
from ..limits import check_count
from ..mission.model import Mission
from ..mission.spaces import Theta
from ..problem import FalsifyResult, corners, sample_uniform
from ._programs import mission_program
from ._results import CERTIFIED as CERTIFIED
from ._results import INCONCLUSIVE as INCONCLUSIVE
from ._results import VIOLATED as VIOLATED
from ._results import CertifyResult as CertifyResult
from ._results import ConstraintBound, bounds_verdict, combine_verdicts

#: A box of chi: its lower and upper corners.
Box = tuple[np.ndarray, np.ndarray]

#: Children bounded per vmapped call (half as many boxes are split per round).
BATCH = 64


def check_budget(max_boxes: int, tolerance: float, time_limit: float) -> None:
    """SpecError for a budget that makes no sense (the option names are the CLI's)."""
    if max_boxes < 1:
        raise SpecError(f"--max-boxes must be at least 1, got {max_boxes}")
    check_count("max_boxes", max_boxes, option="--max-boxes")
    if not (tolerance >= 0 and math.isfinite(tolerance)):
        raise SpecError(f"--tolerance must be a non-negative number, got {tolerance}")
    if not (time_limit > 0 and math.isfinite(time_limit)):
        raise SpecError(f"--time-limit must be a positive number of seconds, got {time_limit}")


def _split(lo: np.ndarray, hi: np.ndarray, dim: int) -> tuple[Box, Box]:
    mid = 0.5 * (lo[dim] + hi[dim])
    left_hi, right_lo = hi.copy(), lo.copy()
    left_hi[dim] = mid
    right_lo[dim] = mid
    return (lo, left_hi), (right_lo, hi)


def _choose(score: np.ndarray, lo: np.ndarray, hi: np.ndarray, width: np.ndarray) -> int:
    """The dimension to split: the highest score, else the widest normalised side; -1 if the
    box cannot be split."""
    side = np.where(width > 0, (hi - lo) / np.where(width > 0, width, 1.0), 0.0)
    if side.size == 0 or side.max() <= 0:
        return -1
    if np.isfinite(score).all() and score.max() > 0:
        return int(np.argmax(np.where(side > 0, score, -1.0)))
    return int(np.argmax(side))


class Certifier:
    """The certifier of one plan: its engine (affine or interval) and data, ready to run.

    Build once, run with several budgets (each run starts afresh from the whole box).
    """

    def __init__(
        self, mission: Mission, theta: Theta, *, seed: int = 0, smoothing: float = 1000.0
    ) -> None:
        if not jax.config.read("jax_enable_x64"):
            raise ValueError("certification needs float64: call "
                             "jax.config.update('jax_enable_x64', True) first")
        self.mission = mission
        self.theta = {k: jnp.asarray(v, jnp.float64) for k, v in theta.items()}
        self.seed = seed
        self.program = mission_program(mission, smoothing)
        self.bounder = self.program.bounder
        self.problem = self.program.problem
        self.engine, self.data = self.bounder.prepare(self.theta, seed=seed)
        self._found: FalsifyResult | None = None  # the falsifier's result, for every target

    def evaluate(
        self, boxes: list[Box], target: int = 0
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Lower bounds, split scores and the target's exact value at the centres of up to
        BATCH boxes."""
        count = len(boxes)
        los = np.stack([b[0] for b in boxes] + [boxes[0][0]] * (BATCH - count))
        his = np.stack([b[1] for b in boxes] + [boxes[0][1]] * (BATCH - count))
        value, score, rho_c = self.program.batched(self.engine)(
            self.data, self.theta, jnp.asarray(los), jnp.asarray(his), jnp.asarray(target)
        )
        return np.asarray(value)[:count], np.asarray(score)[:count], np.asarray(rho_c)[:count]

    def initial_upper(
        self, rng: np.random.Generator, falsify: bool, target: int = 0
    ) -> tuple[float, np.ndarray]:
        """The target's lowest exact value at the nominal chi, the centre, corners, a uniform
        sample and (with ``falsify``) the falsifier's worst case."""
        space = self.problem.chi
        cands = np.concatenate([
            space.nominal[None],
            (0.5 * (space.lower + space.upper))[None],
            corners(space, rng, 256),
            sample_uniform(space, rng, 256),
        ])
        rho = np.asarray(self.program.exact(self.theta, jnp.asarray(cands)))[:, target]
        rho = np.where(np.isnan(rho), -np.inf, rho)
        best = int(np.argmin(rho))
        upper, chi = float(rho[best]), cands[best]
        if falsify and upper >= 0 and space.size:
            if self._found is None:
                self._found = self.program.falsifier()(self.theta, rng)
            found = self._found
            if target == 0:
                value, found_chi = found.rho, found.chi
            else:
                value = float(found.constraint_margins[target - 1])
                found_chi = found.constraint_chis[target - 1]
            if math.isnan(value) or value < upper:
                upper = -math.inf if math.isnan(value) else float(value)
                chi = found_chi
        return upper, chi

    def run(
        self,
        *,
        max_boxes: int = 20000,
        tolerance: float = 0.0,
        time_limit: float = 60.0,
        falsify: bool = True,
        progress: Callable[[int, float, float], None] | None = None,
        start: float | None = None,
        target: int = 0,
    ) -> CertifyResult:
        """Branch and bound from the whole box (see the module docstring) on the target: 0
        the spec's robustness, j >= 1 the margin of hard constraint j - 1 (certified when its
        lower bound is >= 0, not > 0)."""
        start = time.perf_counter() if start is None else start
        strict = target == 0
        space = self.problem.chi
        width = space.upper - space.lower
        upper, upper_chi = self.initial_upper(np.random.default_rng(self.seed), falsify,
                                              target)
        counter = itertools.count()
        heap: list[tuple[float, int, np.ndarray, np.ndarray, int]] = []
        pruned_floor = math.inf
        pruned_box: tuple[np.ndarray, np.ndarray] | None = None

        def push(lo: np.ndarray, hi: np.ndarray, value: float, score: np.ndarray) -> None:
            nonlocal pruned_floor, pruned_box
            if value >= upper:  # cannot hold anything below U
                if value < pruned_floor:
                    pruned_floor, pruned_box = value, (lo, hi)
                return
            heapq.heappush(heap, (value, next(counter), lo, hi, _choose(score, lo, hi, width)))

        def note_centres(rho_c: np.ndarray, centres: np.ndarray) -> None:
            nonlocal upper, upper_chi
            i = int(np.argmin(rho_c))
            if rho_c[i] < upper:
                upper, upper_chi = float(rho_c[i]), centres[i]

        def global_lower() -> float:
            return min(heap[0][0] if heap else math.inf, pruned_floor)

        root = (space.lower.copy(), space.upper.copy())
        value, score, rho_c = self.evaluate([root], target)
        note_centres(rho_c, (0.5 * (root[0] + root[1]))[None])
        boxes = 1
        push(*root, float(value[0]), score[0])
        while True:
            lower = global_lower()
            stop: str | None = bounds_verdict(lower, upper, strict)
            if stop is not None and tolerance <= 0:
                break
            if upper - lower <= tolerance:
                stop = "tolerance"
                break
            if boxes + 2 > max_boxes:
                stop = "max-boxes"
                break
            if time.perf_counter() - start >= time_limit:
                stop = "time-limit"
                break
            parents: list[tuple[float, int, np.ndarray, np.ndarray, int]] = []
            while heap and len(parents) < min(BATCH // 2, (max_boxes - boxes) // 2):
                entry = heapq.heappop(heap)
                if entry[4] < 0:  # a point: its bound cannot improve; keep it aside
                    if entry[0] < pruned_floor:
                        pruned_floor, pruned_box = entry[0], (entry[2], entry[3])
                    continue
                parents.append(entry)
            if not parents:
                stop = "exhausted"
                break
            children = [
                (child, value_p)
                for value_p, _, lo, hi, dim in parents
                for child in _split(lo, hi, dim)
            ]
            value, score, rho_c = self.evaluate([c for c, _ in children], target)
            boxes += len(children)
            note_centres(rho_c, np.stack([0.5 * (c[0] + c[1]) for c, _ in children]))
            for i, ((lo, hi), value_p) in enumerate(children):
                # a child lies inside its parent, so the parent's bound holds on it too
                push(lo, hi, max(float(value[i]), value_p), score[i])
            if progress is not None:
                progress(boxes, global_lower(), upper)

        lower = global_lower()
        worst_lo, worst_hi = root
        if heap and not (pruned_box is not None and pruned_floor < heap[0][0]):
            worst_lo, worst_hi = heap[0][2], heap[0][3]
        elif pruned_box is not None:
            worst_lo, worst_hi = pruned_box
        verdict = bounds_verdict(lower, upper, strict) or INCONCLUSIVE
        return CertifyResult(
            verdict=verdict,
            lower=float(lower),
            upper=float(upper),
            boxes=boxes,
            seconds=time.perf_counter() - start,
            stop=str(stop),  # always set when the loop ends
            method=self.engine,
            worst_lo=np.asarray(worst_lo),
            worst_hi=np.asarray(worst_hi),
            upper_chi=np.asarray(upper_chi),
            limiting=self.bounder.limiting(self.engine, self.data, worst_lo, worst_hi),
            names=tuple(space.names),
            spec_verdict=verdict,
        )

    def run_all(self, **options: Any) -> CertifyResult:
        """The spec, then each hard constraint, each by its own branch and bound within the
        same budget (``time_limit`` counts from ``start`` for all of them); the verdict is
        certified only if all are."""
        spec = self.run(**options)
        names = list(self.mission.constraints)
        if not names:
            return spec
        bounds = []
        for j, name in enumerate(names, start=1):
            begin = time.perf_counter()
            r = self.run(**{**options, "target": j})
            bounds.append(ConstraintBound(name, r.verdict, r.lower, r.upper, r.upper_chi,
                                          r.boxes, time.perf_counter() - begin, r.stop))
        start = options.get("start")
        seconds = time.perf_counter() - start if start is not None else spec.seconds + sum(
            b.seconds for b in bounds)
        return replace(
            spec,
            verdict=combine_verdicts([spec.verdict, *(b.verdict for b in bounds)]),
            constraints=tuple(bounds),
            seconds=seconds,
        )


def certify_plan(
    mission: Mission,
    theta: Theta,
    *,
    max_boxes: int = 20000,
    tolerance: float = 0.0,
    time_limit: float = 60.0,
    seed: int = 0,
    smoothing: float = 1000.0,
    falsify: bool = True,
    progress: Callable[[int, float, float], None] | None = None,
) -> CertifyResult:
    """Bound min over the chi box of the plan's exact robustness from both sides, and the
    margin of every hard constraint (see ``Certifier.run_all``).

    ``time_limit`` counts from this call (compilation included); ``falsify`` runs the
    falsifier (default settings) for a good U from the start; ``smoothing`` is the k its
    local searches follow; ``progress(boxes, lower, upper)`` is called after every batch.
    """
    start = time.perf_counter()
    certifier = Certifier(mission, theta, seed=seed, smoothing=smoothing)
    return certifier.run_all(max_boxes=max_boxes, tolerance=tolerance, time_limit=time_limit,
                             falsify=falsify, progress=progress, start=start)
