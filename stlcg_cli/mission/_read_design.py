"""Reading the design (theta) and exogenous (chi) sections of a mission file."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from ..dynamics.base import Model
from ..errors import SpecError, did_you_mean
from ._reading import (
    DESIGN_KINDS,
    INTERPOLATIONS,
    ReaderBase,
    _fmt,
)
from .model import Box, Design, Exogenous, knot_count


class DesignSections(ReaderBase):
    """The design sections of the mission reader."""

    def design(self, node: Node, model: Model, steps: int) -> Design:
        doc = self.doc
        entries = {key: (k, v) for key, k, v in doc.mapping(node, f"{self.prefix}design")}
        if "kind" not in entries:
            raise self.err(
                f"{self.prefix}design is missing the required key 'kind' "
                f"({' or '.join(DESIGN_KINDS)})", node
            )
        kind = doc.choice(entries["kind"][1], f"{self.prefix}design.kind", DESIGN_KINDS)
        common = ("kind", "knot_every", "interpolation", "init")
        if kind == "tracking":
            f = doc.fields(
                node, f"{self.prefix}design", (*common, "bounds", "actuator_limits"),
                required=("kind", "bounds"),
                explain={"input_bounds": "a tracking design boxes every entry of theta with "
                         "'bounds' (input_bounds belongs to open-loop designs; actuator "
                         "limits of a tracking design are 'actuator_limits')"},
            )
        else:
            f = doc.fields(
                node, f"{self.prefix}design", (*common, "input_bounds"),
                required=("kind", "input_bounds"),
                explain={"bounds": "an open-loop design boxes each input with 'input_bounds' "
                         "('bounds' belongs to tracking designs)",
                         "actuator_limits": "an open-loop design's inputs are already boxed "
                         "by 'input_bounds'; actuator_limits saturate a tracking design's "
                         "feedback"},
            )
        knot_every = 1
        if "knot_every" in f:
            knot_every = doc.integer(f["knot_every"][1], f"{self.prefix}design.knot_every")
            if knot_every < 1:
                raise self.err(f"{self.prefix}design.knot_every must be an integer >= 1, got "
                               f"{knot_every}", f["knot_every"][1])
        interpolation = "hold"
        if "interpolation" in f:
            interpolation = doc.choice(f["interpolation"][1], f"{self.prefix}design.interpolation",
                                       INTERPOLATIONS)
        knots = knot_count(steps, knot_every, interpolation)
        n, m = len(model.states), len(model.inputs)

        bounds: tuple[float, float] | None = None
        input_bounds: dict[str, tuple[float, float]] = {}
        if kind == "tracking":
            bounds = self.pair(f["bounds"][1], f"{self.prefix}design.bounds")
            column_bounds = [bounds] * max(n, m)
        else:
            ib_node = f["input_bounds"][1]
            ib_what = f"{self.prefix}design.input_bounds"
            for key, key_node, value_node in doc.mapping(ib_node, ib_what):
                if key not in model.inputs:
                    raise self.err(
                        f"unknown input '{key}' in design.input_bounds"
                        f"{did_you_mean(key, list(model.inputs))}; model '{model.id}' has "
                        f"inputs: {', '.join(model.inputs)}",
                        key_node,
                    )
                input_bounds[key] = self.pair(value_node, f"{self.prefix}design.input_bounds.{key}")
            missing = [u for u in model.inputs if u not in input_bounds]
            if missing:
                raise self.err(
                    f"{ib_what} must box every input; missing: " + ", ".join(missing),
                    ib_node,
                )
            input_bounds = {u: input_bounds[u] for u in model.inputs}
            column_bounds = [input_bounds[u] for u in model.inputs]

        if kind == "tracking":
            shapes = {
                "K": ((m, n), None, f"{m} x {n} (one row per input, one column per state)"),
                "u_ref": ((knots, m), (m,), f"{knots} x {m} (knots x inputs) or {m} (inputs)"),
                "x_ref": ((knots, n), (n,), f"{knots} x {n} (knots x states) or {n} (states)"),
            }
            explain = {"u": "'u' is the plan of an open-loop design; a tracking design has "
                       "K, u_ref and x_ref"}
        else:
            shapes = {"u": ((knots, m), (m,), f"{knots} x {m} (knots x inputs) or {m} (inputs)")}
            explain = {k: f"'{k}' belongs to a tracking design; an open-loop design has u"
                       for k in ("K", "u_ref", "x_ref")}
        given: dict[str, np.ndarray] = {}
        if "init" in f:
            init = doc.fields(f["init"][1], f"{self.prefix}design.init", tuple(shapes),
                              explain=explain)
            for key, (_, value_node) in init.items():
                full, short, expected = shapes[key]
                given[key] = self.init_array(
                    value_node, f"{self.prefix}design.init.{key}", full, short, expected,
                    bounds if kind == "tracking" else None, column_bounds,
                    f"{self.prefix}design.bounds" if kind == "tracking"
                    else f"{self.prefix}design.input_bounds",
                    model.inputs,
                )
        init_arrays: dict[str, np.ndarray] = {}
        for key, (full, _, _) in shapes.items():
            if key in given:
                arr = given[key]
            elif kind == "tracking":
                lo, hi = bounds if bounds is not None else (-np.inf, np.inf)
                arr = np.full(full, float(np.clip(0.0, lo, hi)))
            else:
                centre = np.array([(lo + hi) / 2 for lo, hi in column_bounds])
                arr = np.broadcast_to(centre, full).astype(float)
            arr = np.array(arr, dtype=float)
            arr.setflags(write=False)
            init_arrays[key] = arr
        return Design(
            kind=kind,
            bounds=bounds,
            input_bounds=input_bounds,
            knot_every=knot_every,
            interpolation=interpolation,
            init=init_arrays,
            actuator_limits=self.actuator_limits(f.get("actuator_limits"), model),
        )

    def init_array(
        self,
        node: Node,
        what: str,
        full: tuple[int, int],
        short: tuple[int] | None,
        expected: str,
        bounds: tuple[float, float] | None,
        column_bounds: Sequence[tuple[float, float]],
        bounds_name: str,
        inputs: Sequence[str],
    ) -> np.ndarray:
        """A nested list of numbers of the full shape (or a row broadcast over knots)."""
        doc = self.doc
        rows = doc.sequence(node, what)
        values: list[list[float]] = []
        cells: list[list[Node]] = []
        if rows and all(isinstance(r, SequenceNode) for r in rows):
            width = None
            for i, row in enumerate(rows):
                items = doc.sequence(row, f"{what}[{i}]")
                if width is None:
                    width = len(items)
                elif len(items) != width:
                    raise self.err(
                        f"{what} must be rectangular: row {i} has {len(items)} entries, "
                        f"row 0 has {width}",
                        row,
                    )
                values.append([doc.number(c, f"{what}[{i}][{j}]") for j, c in enumerate(items)])
                cells.append(items)
            shape: tuple[int, ...] = (len(rows), width or 0)
        else:
            for i, item in enumerate(rows):
                if isinstance(item, SequenceNode):
                    raise self.err(f"{what} mixes numbers and lists (entry {i} is a list)", item)
            values = [[doc.number(c, f"{what}[{i}]") for i, c in enumerate(rows)]]
            cells = [list(rows)]
            shape = (len(rows),)
        if shape != full and shape != short:
            shown = " x ".join(str(s) for s in shape)
            raise self.err(f"{what} must be {expected}, got {shown}", node)
        for i, (row_values, row_cells) in enumerate(zip(values, cells)):
            for j, (value, cell) in enumerate(zip(row_values, row_cells)):
                lo, hi = bounds if bounds is not None else column_bounds[j]
                if not lo <= value <= hi:
                    index = f"[{i}][{j}]" if len(shape) == 2 else f"[{j}]"
                    box = bounds_name if bounds is not None else f"{bounds_name}.{inputs[j]}"
                    raise self.err(
                        f"{what}{index} = {_fmt(value)} is outside {box} "
                        f"[{_fmt(lo)}, {_fmt(hi)}]",
                        cell,
                    )
        arr = np.array(values[0] if len(shape) == 1 else values, dtype=float)
        return np.broadcast_to(arr, full).astype(float) if arr.shape != full else arr

    # ------------------------------------------------------------------ exogenous

    def box(self, node: Node, what: str, *, allow_number: bool = False) -> Box:
        """[lo, hi], {lo, hi, nominal} or (where allowed) b meaning [-b, b]."""
        doc = self.doc
        forms = "[lo, hi] or {lo: ..., hi: ..., nominal: ...}"
        if allow_number:
            forms += " or a number b meaning [-b, b]"
        if isinstance(node, SequenceNode):
            lo, hi = self.pair(node, what)
            return Box(lo, hi, (lo + hi) / 2)
        if isinstance(node, MappingNode):
            f = doc.fields(node, what, ("lo", "hi", "nominal"), required=("lo", "hi"))
            lo = doc.number(f["lo"][1], f"{what}.lo")
            hi = doc.number(f["hi"][1], f"{what}.hi")
            if lo > hi:
                raise self.err(f"{what}: the box [{_fmt(lo)}, {_fmt(hi)}] is empty: lo > hi",
                               node)
            nominal = (lo + hi) / 2
            if "nominal" in f:
                nominal = doc.number(f["nominal"][1], f"{what}.nominal")
                if not lo <= nominal <= hi:
                    raise self.err(
                        f"{what}.nominal {_fmt(nominal)} is outside its box "
                        f"[{_fmt(lo)}, {_fmt(hi)}]",
                        f["nominal"][1],
                    )
            return Box(lo, hi, nominal)
        if allow_number and isinstance(node, ScalarNode):
            value = doc.scalar(node, what)
            if isinstance(value, (int, float, str)) and not isinstance(value, bool):
                try:
                    b = doc.number(node, what)
                except SpecError:
                    b = None
                if b is not None:
                    if b < 0:
                        raise self.err(
                            f"{what}: a number b means the box [-b, b], so it must be >= 0, "
                            f"got {_fmt(b)}",
                            node,
                        )
                    return Box(-b, b, 0.0)
        raise self.err(f"{what} must be a box: {forms}; got {doc.describe(node, what)}", node)

    def exogenous(
        self,
        entry: tuple[Node, Node] | None,
        model: Model,
        fixed_states: Mapping[str, Node],
    ) -> Exogenous:
        if entry is None:
            return Exogenous()
        doc = self.doc
        f = doc.fields(entry[1], f"{self.prefix}exogenous",
                       ("initial_state", "params", "disturbance"))
        states: dict[str, Box] = {}
        params: dict[str, Box] = {}
        disturbance: dict[str, Box] = {}
        if "initial_state" in f:
            for key, key_node, value_node in doc.mapping(f["initial_state"][1],
                                                         f"{self.prefix}exogenous.initial_state"):
                self.check_state(key, key_node, model, f"{self.prefix}exogenous.initial_state")
                if key in fixed_states:
                    line = fixed_states[key].start_mark.line + 1
                    raise self.err(
                        f"state '{key}' is both fixed by initial_state (line {line}) and "
                        "exogenous; give it in one place only",
                        key_node,
                    )
                states[key] = self.box(value_node, f"{self.prefix}exogenous.initial_state.{key}")
        if "params" in f:
            for key, key_node, value_node in doc.mapping(f["params"][1],
                                                         f"{self.prefix}exogenous.params"):
                self.check_param(key, key_node, model, f"{self.prefix}exogenous.params")
                params[key] = self.box(value_node, f"{self.prefix}exogenous.params.{key}")
                for end in (params[key].lo, params[key].hi):
                    problem = model.param_problem(key, end)
                    if problem is not None:
                        raise self.err(f"{self.prefix}exogenous.params.{key}: {problem}; the box "
                                       f"[{_fmt(params[key].lo)}, {_fmt(params[key].hi)}] "
                                       "leaves it", value_node)
        if "disturbance" in f:
            for key, key_node, value_node in doc.mapping(f["disturbance"][1],
                                                         f"{self.prefix}exogenous.disturbance"):
                if key not in model.disturbances:
                    if not model.disturbances:
                        raise self.err(f"model '{model.id}' has no disturbance inputs", key_node)
                    raise self.err(
                        f"unknown disturbance '{key}' in exogenous.disturbance"
                        f"{did_you_mean(key, list(model.disturbances))}; model '{model.id}' "
                        f"has: {', '.join(model.disturbances)}",
                        key_node,
                    )
                disturbance[key] = self.box(value_node, f"{self.prefix}exogenous.disturbance.{key}",
                                            allow_number=True)
        return Exogenous(initial_state=states, params=params, disturbance=disturbance)

    # ------------------------------------------------ constraints, actuator limits, costs
    # (issue 11: hard constraints kept apart from the spec, saturation, quadratic costs)

    def actuator_limits(
        self, entry: tuple[Node, Node] | None, model: Model
    ) -> dict[str, tuple[float, float]]:
        """design.actuator_limits: input -> [lo, hi] (either side may be null: unlimited)."""
        if entry is None:
            return {}
        out: dict[str, tuple[float, float]] = {}
        what = f"{self.prefix}design.actuator_limits"
        for key, key_node, value_node in self.doc.mapping(entry[1], what):
            self.check_input(key, key_node, model, f"{self.prefix}design.actuator_limits")
            lo, hi = self.optional_pair(value_node, f"{self.prefix}design.actuator_limits.{key}")
            out[key] = (-np.inf if lo is None else lo, np.inf if hi is None else hi)
        return {u: out[u] for u in model.inputs if u in out}
