"""Reading the constraints, cost and planner sections of a mission file."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import TypeVar

from yaml.nodes import Node

from ..dynamics.base import Model
from ..errors import SpecError, did_you_mean
from ..limits import COUNTS, SEED_MAX, check_smoothing
from ..stl import ast
from ..stl.parser import (
    parse_expression,
)
from ._reading import (
    MULTIPLE_TOLERANCE,
    PLANNER_KEYS,
    PLANNER_METHODS,
    PLANNER_OBJECTIVES,
    PLANNER_SWITCHES,
    ReaderBase,
    _expression_names,
    _fmt,
)
from .model import Constraint, Cost

#: An integer or a float setting, returned with its own type.
_Number = TypeVar("_Number", int, float)


class ExtraSections(ReaderBase):
    """The extras sections of the mission reader."""

    def constraints(
        self,
        entry: tuple[Node, Node] | None,
        model: Model,
        signals: Mapping[str, ast.Expr],
        dt: float,
        steps: int,
    ) -> dict[str, Constraint]:
        """constraints: name -> {expr, bounds: [lo, hi], window: [a, b]} (window optional)."""
        if entry is None:
            return {}
        doc = self.doc
        known = [*model.states, *model.inputs, "t", *signals]
        out: dict[str, Constraint] = {}
        for key, key_node, value_node in doc.mapping(entry[1], f"{self.prefix}constraints"):
            what = f"{self.prefix}constraints.{key}"
            f = doc.fields(
                value_node, what, ("expr", "bounds", "window"), required=("expr", "bounds"),
                explain={"input": "actuator limits of a tracking design (saturation inside "
                         "the loop) go in design.actuator_limits; to bound the input the "
                         "controller commands, write expr: <input>"},
            )
            expr_node, text = self.stl_text(f["expr"][1], f"{what}.expr")
            try:
                expr = parse_expression(text)
            except SpecError as error:
                raise doc.relocate(error, expr_node) from None
            expr = self.agent_expression(expr, expr_node)
            for n in _expression_names(expr):
                if n.name not in known:
                    raise self.err_in_string(
                        f"unknown name '{n.name}' in constraint '{key}'"
                        f"{did_you_mean(n.name, known)}; a constraint may use the states, "
                        f"inputs, t and signals: {', '.join(known)}",
                        expr_node, n.span,
                    )
            lo, hi = self.optional_pair(f["bounds"][1], f"{what}.bounds")
            first, last, window = 0, steps, None
            if "window" in f:
                first, last, window = self.constraint_window(f["window"][1], what, dt, steps)
            out[key] = Constraint(
                name=key, expr=expr, text=text, lo=lo, hi=hi, first=first, last=last,
                window=window, line=key_node.start_mark.line + 1,
                column=key_node.start_mark.column + 1,
            )
        return out

    def constraint_window(
        self, node: Node, what: str, dt: float, steps: int
    ) -> tuple[int, int, tuple[float, float]]:
        """[a, b] in seconds, multiples of dt, 0 <= a <= b; b past the horizon is clamped."""
        doc = self.doc
        items = doc.sequence(node, f"{what}.window")
        if len(items) != 2:
            raise self.err(f"{what}.window must be a list [a, b] of two times in seconds, got "
                           f"{len(items)} entries", node)
        values = []
        for i, item in enumerate(items):
            raw = doc.scalar(item, f"{what}.window[{i}]")
            if i == 1 and isinstance(raw, (float, str)) and str(raw).strip().lower() in (
                "inf", ".inf", "+inf", "+.inf"
            ):
                values.append(math.inf)
                continue
            values.append(doc.number(item, f"{what}.window[{i}]"))
        a, b = values
        if a < 0:
            raise self.err(f"{what}.window starts before t = 0 ({_fmt(a)} s)", items[0])
        if a > b:
            raise self.err(f"{what}.window [{_fmt(a)}, {_fmt(b)}] is empty: a > b", node)
        if a > steps * dt * (1 + MULTIPLE_TOLERANCE):
            raise self.err(f"{what}.window starts at {_fmt(a)} s, after the horizon "
                           f"({_fmt(steps * dt)} s)", items[0])
        bounds = []
        for value, item, which in ((a, items[0], "start"), (b, items[1], "end")):
            if math.isinf(value):
                bounds.append(steps)
                continue
            ratio = value / dt
            k = round(ratio)
            if abs(ratio - k) > MULTIPLE_TOLERANCE * max(1.0, abs(ratio)):
                raise self.err(f"{what}.window's {which} {_fmt(value)} s is not a multiple of "
                               f"dt = {_fmt(dt)} s ({ratio:.6g} steps)", item)
            bounds.append(min(int(k), steps))
        return bounds[0], bounds[1], (a, b)

    def cost(self, entry: tuple[Node, Node] | None, model: Model) -> Cost:
        """cost: effort_weight (L1) and quadratic state, input and terminal weights."""
        if entry is None:
            return Cost()
        doc = self.doc
        keys = ("effort_weight", "state_weights", "state_targets", "input_weights",
                "terminal_weights")
        f = doc.fields(entry[1], f"{self.prefix}cost", keys)
        weight = 0.0
        if "effort_weight" in f:
            node = f["effort_weight"][1]
            weight = doc.number(node, f"{self.prefix}cost.effort_weight")
            if weight < 0:
                raise self.err(f"{self.prefix}cost.effort_weight must be >= 0, got "
                               f"{_fmt(weight)}", node)
        tables: dict[str, dict[str, float]] = {}
        for key in keys[1:]:
            tables[key] = {}
            if key not in f:
                continue
            names = model.inputs if key == "input_weights" else model.states
            noun = "input" if key == "input_weights" else "state"
            for name, name_node, value_node in doc.mapping(f[key][1], f"{self.prefix}cost.{key}"):
                if name not in names:
                    raise self.err(
                        f"unknown {noun} '{name}' in cost.{key}{did_you_mean(name, list(names))}"
                        f"; model '{model.id}' has {noun}s: {', '.join(names)}",
                        name_node,
                    )
                value = doc.number(value_node, f"{self.prefix}cost.{key}.{name}")
                if key != "state_targets" and value < 0:
                    raise self.err(f"{self.prefix}cost.{key}.{name} must be >= 0, got "
                                   f"{_fmt(value)}", value_node)
                tables[key][name] = value
        if "state_targets" in f:
            weighted = {*tables["state_weights"], *tables["terminal_weights"]}
            for name, name_node, _ in doc.mapping(f["state_targets"][1],
                                                  f"{self.prefix}cost.state_targets"):
                if name not in weighted:
                    raise self.err(
                        f"{self.prefix}cost.state_targets.{name} has no weight: give '{name}' a "
                        "weight in "
                        f"{self.prefix}cost.state_weights or {self.prefix}cost.terminal_weights",
                        name_node)
        return Cost(
            effort_weight=weight,
            state_weights=tables["state_weights"],
            state_targets=tables["state_targets"],
            input_weights=tables["input_weights"],
            terminal_weights=tables["terminal_weights"],
        )

    # ------------------------------------------------------------------ planner

    def planner(self, entry: tuple[Node, Node] | None) -> dict[str, object]:
        if entry is None:
            return {}
        doc = self.doc
        f = doc.fields(entry[1], "planner", tuple(PLANNER_KEYS))
        out: dict[str, object] = {}
        checks: dict[str, Callable[[Node, str], object]] = {
            "method": lambda n, w: doc.choice(n, w, PLANNER_METHODS),
            "objective": lambda n, w: doc.choice(n, w, PLANNER_OBJECTIVES),
            "int>=1": lambda n, w: self._bounded(doc.integer(n, w), n, w, 1, "an integer >= 1"),
            "int>=0": lambda n, w: self._bounded(doc.integer(n, w), n, w, 0, "an integer >= 0"),
            "int>=4": lambda n, w: self._bounded(doc.integer(n, w), n, w, 4, "an integer >= 4"),
            "number>0": lambda n, w: self._positive(doc.number(n, w), n, w),
            "number>=0": lambda n, w: self._bounded(doc.number(n, w), n, w, 0, "a number >= 0"),
            "boolean": lambda n, w: self._flag(n, w),
            "search": lambda n, w: self._switch(n, w, PLANNER_SWITCHES["search"]),
            "mip_seed": lambda n, w: self._switch(n, w, PLANNER_SWITCHES["mip_seed"]),
        }
        for key in PLANNER_KEYS:
            if key in f:
                value = out[key] = checks[PLANNER_KEYS[key]](f[key][1], f"planner.{key}")
                limit = SEED_MAX if key == "seed" else COUNTS.get(key)
                if limit is not None and isinstance(value, int) and value > limit:
                    raise self.err(f"planner.{key} is {value:,}, above the limit of "
                                   f"{limit:,}", f[key][1])
        smoothing = out.get("smoothing")
        if isinstance(smoothing, (int, float)):  # a number > 0 when present
            try:
                check_smoothing(float(smoothing), "planner.smoothing")
            except SpecError as error:
                raise self.err(error.message, f["smoothing"][1]) from None
        return out

    def _flag(self, node: Node, what: str) -> bool:
        value = self.doc.scalar(node, what)
        if not isinstance(value, bool):
            raise self.err(f"{what} must be true or false, got {value!r}", node)
        return value

    def _switch(self, node: Node, what: str, words: tuple[str, ...]) -> str:
        """One of ``words``; YAML true means the first (auto), false the last (off)."""
        value = self.doc.scalar(node, what)
        if isinstance(value, bool):
            return words[0] if value else words[-1]
        return self.doc.choice(node, what, words)

    def _bounded(self, value: _Number, node: Node, what: str, least: float, expected: str
                 ) -> _Number:
        if value < least:
            raise self.err(f"{what} must be {expected}, got {_fmt(value)}", node)
        return value

    def _positive(self, value: float, node: Node, what: str) -> float:
        if not value > 0:
            raise self.err(f"{what} must be a positive number, got {_fmt(value)}", node)
        return value
