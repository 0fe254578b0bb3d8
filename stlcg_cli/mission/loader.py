"""Reading mission files: YAML text in, a validated :class:`~.model.Mission` out.

Every problem, from a YAML syntax error to a misspelt signal inside a spec string, is a
:class:`~stlcg_cli.errors.SpecError` at the file, line and column of the offending node, saying
what was expected. The whole file is validated before anything is computed from it. The schema
is documented in ``docs/mission-schema.md`` and, for editors, in
``stlcg_cli/schemas/mission.schema.json``.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from ..dynamics.base import Model
from ..dynamics.registry import get_model
from ..errors import SpecError, did_you_mean
from ..limits import COUNTS, HORIZON_STEPS, SEED_MAX, check_nesting, check_smoothing
from ..stl import ast
from ..stl.analysis import interval_steps
from ..stl.desugar import resolve_groups
from ..stl.parser import (
    formula_references,
    parse_expression,
    parse_formula_with,
    resolve_references,
)
from ..stl.regions import (
    REGION_KINDS,
    BallRegion,
    BoxRegion,
    GroupItem,
    HalfspaceRegion,
    PolygonRegion,
    Region,
    RegionError,
)
from .model import Box, Constraint, Cost, Design, Exogenous, Mission, knot_count
from .yamlnodes import Document, compose

TOP_LEVEL = (
    "name",
    "description",
    "dynamics",
    "time",
    "initial_state",
    "signals",
    "formulas",
    "regions",
    "groups",
    "spec",
    "design",
    "exogenous",
    "cost",
    "constraints",
    "planner",
)
REQUIRED = ("name", "dynamics", "time", "spec", "design")
DESIGN_KINDS = ("tracking", "open-loop")
INTERPOLATIONS = ("hold", "linear")
PLANNER_METHODS = ("cg", "dr", "nominal", "mip")
PLANNER_OBJECTIVES = ("mean", "soft-worst")
#: planner.search and planner.mip_seed: a word, or a YAML boolean (true: the first word).
PLANNER_SWITCHES = {"search": ("auto", "always", "off"), "mip_seed": ("auto", "on", "off")}
#: Planner settings: key -> (kind, constraint); ints >= 1 unless said otherwise.
PLANNER_KEYS: dict[str, str] = {
    "method": "method",
    "initial_examples": "int>=1",
    "max_rounds": "int>=1",
    "smoothing": "number>0",
    "tolerance": "number>=0",
    "inner_iterations": "int>=1",
    "adversary_iterations": "int>=1",
    "objective": "objective",
    "dr_examples": "int>=1",
    "seed": "int>=0",
    "mip_time_limit": "number>0",
    "mip_facets": "int>=4",
    "search": "search",
    "starts": "int>=1",
    "continuation": "boolean",
    "mip_seed": "mip_seed",
    "mip_seed_time_limit": "number>0",
}
#: The tolerance (relative, in steps) within which the horizon must be a multiple of dt.
MULTIPLE_TOLERANCE = 1e-9

_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")

#: Keys that belong one level down, for a helpful message when written at the top level.
_MISPLACED = {
    key: f"belongs under '{section}', not at the top level"
    for section, keys in (
        ("dynamics", ("model", "params")),
        ("time", ("horizon", "dt")),
        ("design", ("kind", "bounds", "input_bounds", "knot_every", "interpolation", "init",
                    "actuator_limits")),
        ("exogenous", ("disturbance",)),
        ("cost", ("effort_weight", "state_weights", "state_targets", "input_weights",
                  "terminal_weights")),
        ("planner", tuple(PLANNER_KEYS)),
    )
    for key in keys
}


def load_mission(path: str | Path) -> Mission:
    """Read and validate a mission file; SpecError (file, line, column) for any problem."""
    from ..io import read_text_file

    text = read_text_file(path, "mission file", encoding="utf-8-sig", source=str(path))
    return parse_mission(text, source=str(path))


def parse_mission(text: str, source: str | None = None) -> Mission:
    """Validate mission YAML text; ``source`` names the file in error messages."""
    return _Reader(compose(text, source)).mission()


# ----------------------------------------------------------------------------- helpers


@dataclass(frozen=True)
class _Parsed:
    """A spec string as parsed (references unresolved), with the node it came from."""

    name: str
    node: ScalarNode
    text: str
    formula: ast.Formula


def _expression_names(expr: ast.Expr) -> list[ast.Name]:
    """Every Name node of an expression, in source order."""
    if isinstance(expr, ast.Name):
        return [expr]
    if isinstance(expr, ast.Negate):
        return _expression_names(expr.operand)
    if isinstance(expr, ast.BinaryOp):
        return _expression_names(expr.left) + _expression_names(expr.right)
    if isinstance(expr, ast.Call):
        return [n for a in expr.args for n in _expression_names(a)]
    return []


def _formula_names(node: ast.Formula) -> list[ast.Name]:
    """Every signal Name read by a formula's predicates, in source order."""
    if isinstance(node, ast.Predicate):
        return _expression_names(node.left) + _expression_names(node.right)
    return [n for child in ast.children(node) for n in _formula_names(child)]


def _intervals(node: ast.Formula) -> list[ast.Interval]:
    """Every interval written out in a formula (defaults [0, inf] carry no span)."""
    out = [node.interval] if isinstance(node, (*ast.UNARY_TEMPORAL, *ast.BINARY_TEMPORAL)) else []
    return out + [i for child in ast.children(node) for i in _intervals(child)]


def _fmt(x: float) -> str:
    return f"{x:g}"


def _node_at(node: Node, path: Sequence[str | int]) -> Node:
    """The node reached from ``node`` by mapping keys and list indices (as far as they go)."""
    for step in path:
        if isinstance(node, MappingNode) and isinstance(step, str):
            found = [v for k, v in node.value if isinstance(k, ScalarNode) and k.value == step]
            if not found:
                break
            node = found[0]
        elif isinstance(node, SequenceNode) and isinstance(step, int) and step < len(node.value):
            node = node.value[step]
        else:
            break
    return node


def _is_keyword(name: str) -> bool:
    """Whether a name is reserved by the STL language (F, G, U, and, true, inf, ...)."""
    try:
        node = parse_expression(name)
    except SpecError:
        return True
    return not (isinstance(node, ast.Name) and node.name == name)


class _Reader:
    """Reads one composed mission document, section by section."""

    def __init__(self, doc: Document) -> None:
        self.doc = doc
        #: Named regions and groups that spec strings may use (read before any formula).
        self.region_table: dict[str, Region] = {}
        self.group_table: dict[str, tuple[GroupItem, ...]] = {}

    # ------------------------------------------------------------------ located errors

    def err(self, message: str, node: Node | None) -> SpecError:
        return self.doc.error(message, node)

    def err_in_string(self, message: str, node: ScalarNode, span: ast.Span | None) -> SpecError:
        """An error at a position (span) inside a spec string, placed in the file."""
        if span is None:
            return self.err(message, node)
        return self.doc.relocate(SpecError(message, line=span.line, column=span.column), node)

    # ------------------------------------------------------------------ the whole file

    def mission(self) -> Mission:
        doc = self.doc
        root = doc.root
        if root is None:
            raise SpecError(
                "the mission file is empty; it needs at least "
                + ", ".join(REQUIRED),
                text=doc.text, line=1, column=1, source=doc.source,
            )
        if not isinstance(root, MappingNode):
            raise self.err(
                f"a mission file must be a mapping of keys ({', '.join(REQUIRED)}, ...), got "
                f"{doc.describe(root, 'the mission')}",
                root,
            )
        top = doc.fields(root, "the mission", TOP_LEVEL, required=REQUIRED, explain=_MISPLACED)

        name = doc.string(top["name"][1], "name")
        description = (
            doc.string(top["description"][1], "description", nonempty=False).strip()
            if "description" in top
            else ""
        )
        model, params = self.dynamics(top["dynamics"][1])
        horizon, dt, steps = self.time(top["time"][1])
        fixed, fixed_nodes = self.initial_state(top.get("initial_state"), model)
        signals, signal_texts = self.signals(top.get("signals"), model)
        known = {*signals, *model.states, *model.inputs, "t"}
        self.region_table, self.group_table = self.regions_and_groups(top, model, signals)
        parsed = self.formulas(top.get("formulas"), model, signals)
        spec_node = top["spec"][1]
        spec_text = doc.string(spec_node, "spec")
        spec = _Parsed("spec", spec_node, spec_text, self.parse_formula(spec_node, spec_text))
        for p in [*parsed.values(), spec]:
            self.check_formula(p, known, parsed)
            self.check_intervals(p, dt)
        formulas = self.resolve(parsed)
        spec_formula = resolve_references(spec.formula, formulas)
        # named formulas nest and repeat once resolved: the spec as a whole must fit the limits
        check_nesting(spec_formula, lambda message, span: self.err(message, spec_node))
        design = self.design(top["design"][1], model, steps)
        exogenous = self.exogenous(top.get("exogenous"), model, fixed_nodes)
        cost = self.cost(top.get("cost"), model)
        constraints = self.constraints(top.get("constraints"), model, signals, dt, steps)
        planner = self.planner(top.get("planner"))

        # The fixed part of the problem; exogenous components (chi) are overlaid on it, their
        # nominal values live in their boxes.
        initial_state = {s: fixed.get(s, 0.0) for s in model.states}
        all_params = {k: float(v) for k, v in model.params.items()}
        all_params.update(params)

        return Mission(
            name=name,
            model=model,
            params=all_params,
            horizon=horizon,
            dt=dt,
            initial_state=initial_state,
            signals=signals,
            formulas=formulas,
            spec=spec_formula,
            design=design,
            exogenous=exogenous,
            cost=cost,
            constraints=constraints,
            planner=planner,
            description=description,
            source=doc.source,
            text=doc.text,
            signal_texts=signal_texts,
            formula_texts={k: p.text for k, p in parsed.items()},
            spec_text=spec_text,
            regions=dict(self.region_table),
            groups=dict(self.group_table),
        )

    # ------------------------------------------------------------------ dynamics and time

    def dynamics(self, node: Node) -> tuple[Model, dict[str, float]]:
        doc = self.doc
        f = doc.fields(node, "dynamics", ("model", "params"), required=("model",))
        model_node = f["model"][1]
        model_id = doc.string(model_node, "dynamics.model")
        try:
            model = get_model(model_id)
        except SpecError as error:
            raise self.err(error.message, model_node) from None
        params: dict[str, float] = {}
        if "params" in f:
            for key, key_node, value_node in doc.mapping(f["params"][1], "dynamics.params"):
                self.check_param(key, key_node, model, "dynamics.params")
                params[key] = doc.number(value_node, f"dynamics.params.{key}")
                problem = model.param_problem(key, params[key])
                if problem is not None:
                    raise self.err(f"dynamics.params.{key}: {problem}, got "
                                   f"{_fmt(params[key])}", value_node)
        return model, params

    def check_param(self, key: str, key_node: Node, model: Model, where: str) -> None:
        if key in model.params:
            return
        if not model.params:
            raise self.err(f"{where}: model '{model.id}' has no parameters (got '{key}')",
                           key_node)
        raise self.err(
            f"unknown parameter '{key}' in {where}{did_you_mean(key, list(model.params))}; "
            f"model '{model.id}' has: {', '.join(model.params)}",
            key_node,
        )

    def time(self, node: Node) -> tuple[float, float, int]:
        doc = self.doc
        f = doc.fields(node, "time", ("horizon", "dt"), required=("horizon", "dt"))
        dt_node, horizon_node = f["dt"][1], f["horizon"][1]
        dt = doc.number(dt_node, "time.dt")
        if dt <= 0:
            raise self.err(f"time.dt must be a positive number of seconds, got {_fmt(dt)}",
                           dt_node)
        horizon = doc.number(horizon_node, "time.horizon")
        if horizon <= 0:
            raise self.err(
                f"time.horizon must be a positive number of seconds, got {_fmt(horizon)}",
                horizon_node,
            )
        ratio = horizon / dt
        steps = round(ratio)
        if abs(ratio - steps) > MULTIPLE_TOLERANCE * max(1.0, abs(ratio)) or steps < 1:
            raise self.err(
                f"time.horizon {_fmt(horizon)} s must be a whole number of steps of "
                f"dt = {_fmt(dt)} s (it is {ratio:.6g} steps)",
                horizon_node,
            )
        if steps > HORIZON_STEPS:
            raise self.err(
                f"time.horizon / time.dt is {steps:,} steps, above the limit of "
                f"{HORIZON_STEPS:,}", horizon_node,
            )
        return horizon, dt, int(steps)

    def initial_state(
        self, entry: tuple[Node, Node] | None, model: Model
    ) -> tuple[dict[str, float], dict[str, Node]]:
        values: dict[str, float] = {}
        nodes: dict[str, Node] = {}
        if entry is None:
            return values, nodes
        for key, key_node, value_node in self.doc.mapping(entry[1], "initial_state"):
            self.check_state(key, key_node, model, "initial_state")
            values[key] = self.doc.number(value_node, f"initial_state.{key}")
            nodes[key] = key_node
        return values, nodes

    def check_state(self, key: str, key_node: Node, model: Model, where: str) -> None:
        if key not in model.states:
            raise self.err(
                f"unknown state '{key}' in {where}{did_you_mean(key, list(model.states))}; "
                f"model '{model.id}' has states: {', '.join(model.states)}",
                key_node,
            )

    # ------------------------------------------------------------------ signals and formulas

    def check_new_name(self, key: str, key_node: Node, model: Model, what: str) -> None:
        """A name the mission defines (a signal or formula) must be usable in STL text."""
        if not _IDENTIFIER.fullmatch(key):
            raise self.err(
                f"{what} name '{key}' is not a valid name (letters, digits and _, not "
                "starting with a digit)",
                key_node,
            )
        if _is_keyword(key):
            raise self.err(f"{what} name '{key}' is a keyword of the STL language", key_node)
        if key == "t":
            raise self.err(f"{what} name 't' is taken: t is the time signal", key_node)
        for kind, names in (("state", model.states), ("input", model.inputs)):
            if key in names:
                raise self.err(
                    f"{what} name '{key}' shadows the {kind} '{key}' of model '{model.id}'; "
                    "choose another name",
                    key_node,
                )

    def signals(
        self, entry: tuple[Node, Node] | None, model: Model
    ) -> tuple[dict[str, ast.Expr], dict[str, str]]:
        doc = self.doc
        if entry is None:
            return {}, {}
        entries = doc.mapping(entry[1], "signals")
        declared = {key for key, _, _ in entries}
        base = [*model.states, *model.inputs, "t"]
        exprs: dict[str, ast.Expr] = {}
        texts: dict[str, str] = {}
        for key, key_node, value_node in entries:
            self.check_new_name(key, key_node, model, "signal")
            text = doc.string(value_node, f"signals.{key}")
            try:
                expr = parse_expression(text)
            except SpecError as error:
                raise doc.relocate(error, value_node) from None
            for n in _expression_names(expr):
                if n.name in base:
                    continue
                if n.name in declared:
                    message = (
                        f"signal '{key}' uses signal '{n.name}': a signal is defined over the "
                        f"model's states, inputs and t only; write '{n.name}' out"
                    )
                else:
                    message = (
                        f"unknown name '{n.name}' in signal '{key}'{did_you_mean(n.name, base)}; "
                        f"a signal may use the states ({', '.join(model.states)}), the inputs "
                        f"({', '.join(model.inputs)}) and t"
                    )
                raise self.err_in_string(message, value_node, n.span)
            exprs[key] = expr
            texts[key] = text
        return exprs, texts

    def parse_formula(self, node: ScalarNode, text: str) -> ast.Formula:
        try:
            return parse_formula_with(text, self.region_table, self.group_table, resolve=False)
        except SpecError as error:
            raise self.doc.relocate(error, node) from None

    def formulas(
        self, entry: tuple[Node, Node] | None, model: Model, signals: Mapping[str, ast.Expr]
    ) -> dict[str, _Parsed]:
        doc = self.doc
        out: dict[str, _Parsed] = {}
        if entry is None:
            return out
        for key, key_node, value_node in doc.mapping(entry[1], "formulas"):
            self.check_new_name(key, key_node, model, "formula")
            if key in signals:
                raise self.err(f"formula name '{key}' is already a signal's name", key_node)
            text = doc.string(value_node, f"formulas.{key}")
            out[key] = _Parsed(key, value_node, text, self.parse_formula(value_node, text))
        return out

    def check_formula(
        self, p: _Parsed, known: set[str], formulas: Mapping[str, _Parsed]
    ) -> None:
        """Every signal and every formula reference in one formula exists, and has its kind."""
        where = "the spec" if p.name == "spec" else f"formula '{p.name}'"
        for n in _formula_names(p.formula):
            if n.name in known:
                continue
            if n.name in formulas:
                message = (
                    f"'{n.name}' is a formula, not a signal: it cannot be compared or used in "
                    "arithmetic (use it as a formula, e.g. with 'and')"
                )
            else:
                message = (
                    f"unknown signal '{n.name}' in {where}{did_you_mean(n.name, known)}; "
                    f"known signals: {', '.join(sorted(known))}"
                )
            raise self.err_in_string(message, p.node, n.span)
        for ref in formula_references(p.formula):
            if ref.name in formulas:
                continue
            if ref.name in known:
                message = (
                    f"signal '{ref.name}' is used as a formula in {where}: compare it to make "
                    f"one (e.g. '{ref.name} > 0')"
                )
            else:
                hint = did_you_mean(ref.name, [*formulas, *known])
                choices = ", ".join(formulas) if formulas else "none are defined"
                message = f"unknown formula '{ref.name}' in {where}{hint}; formulas: {choices}"
                if not hint:
                    message += f"; signals: {', '.join(sorted(known))}"
            raise self.err_in_string(message, p.node, ref.span)

    def check_intervals(self, p: _Parsed, dt: float) -> None:
        for interval in _intervals(p.formula):
            if interval.span is None:
                continue
            try:
                interval_steps(interval, dt)
            except SpecError as error:
                raise self.err_in_string(error.message, p.node, interval.span) from None

    def resolve(self, parsed: Mapping[str, _Parsed]) -> dict[str, ast.Formula]:
        """Resolve named formulas in dependency order; cycles are errors naming both ends."""
        refs: dict[str, dict[str, ast.FormulaRef]] = {}
        for name, p in parsed.items():
            first: dict[str, ast.FormulaRef] = {}
            for ref in formula_references(p.formula):
                first.setdefault(ref.name, ref)
            refs[name] = first
        resolved: dict[str, ast.Formula] = {}
        on_path: list[str] = []

        def visit(name: str) -> None:
            on_path.append(name)
            for dep in refs[name]:
                if dep in on_path:
                    cycle = [*on_path[on_path.index(dep):], dep]
                    raise self.cycle_error(cycle, parsed, refs)
                if dep not in resolved:
                    visit(dep)
            on_path.pop()
            resolved[name] = resolve_references(parsed[name].formula, resolved)

        for name in parsed:
            if name not in resolved:
                visit(name)
        return {name: resolved[name] for name in parsed}

    def cycle_error(
        self,
        cycle: list[str],
        parsed: Mapping[str, _Parsed],
        refs: Mapping[str, Mapping[str, ast.FormulaRef]],
    ) -> SpecError:
        head = cycle[0]
        if len(cycle) == 2:
            message = f"formula '{head}' refers to itself"
        else:
            chain = f"formula '{head}' refers to '{cycle[1]}'"
            for name in cycle[2:-1]:
                chain += f", which refers to '{name}'"
            message = f"{chain}, which refers back to '{head}'"
        message += "; named formulas may not form a cycle"
        ref = refs[head][cycle[1]]
        return self.err_in_string(message, parsed[head].node, ref.span)

    # ------------------------------------------------------------------ regions and groups

    def regions_and_groups(
        self, top: Mapping[str, tuple[Node, Node]], model: Model, signals: Mapping[str, ast.Expr]
    ) -> tuple[dict[str, Region], dict[str, tuple[GroupItem, ...]]]:
        """The ``regions:`` and ``groups:`` sections (each optional)."""
        quantities = [*model.states, *model.inputs, *signals]
        regions = self.regions(top.get("regions"), model, quantities)
        groups = self.groups(top.get("groups"), model, regions)
        return regions, groups

    def regions(
        self, entry: tuple[Node, Node] | None, model: Model, quantities: Sequence[str]
    ) -> dict[str, Region]:
        out: dict[str, Region] = {}
        if entry is None:
            return out
        for key, key_node, value_node in self.doc.mapping(entry[1], "regions"):
            self.check_region_name(key, key_node, "region")
            out[key] = self.region(key, value_node, quantities)
        return out

    def check_region_name(self, key: str, key_node: Node, what: str) -> None:
        """Region and group names are written in spec text, so they must be names there."""
        if not _IDENTIFIER.fullmatch(key):
            raise self.err(
                f"{what} name '{key}' is not a valid name (letters, digits and _, not "
                "starting with a digit)",
                key_node,
            )
        if _is_keyword(key):
            raise self.err(f"{what} name '{key}' is a keyword of the STL language", key_node)

    def region(self, name: str, node: Node, quantities: Sequence[str]) -> Region:
        doc = self.doc
        what = f"regions.{name}"
        f = doc.fields(node, what, REGION_KINDS)
        if len(f) != 1:
            raise self.err(
                f"{what} must be exactly one of {', '.join(REGION_KINDS)}, e.g. "
                "{box: {px: [0, 1], py: [0, 1]}}"
                + (f"; got {', '.join(f)}" if f else ""),
                node,
            )
        ((kind, (_, body)),) = f.items()
        where = f"{what}.{kind}"

        def component(key: str, key_node: Node) -> str:
            if key not in quantities:
                raise self.err(
                    f"unknown name '{key}' in {where}{did_you_mean(key, list(quantities))}; a "
                    f"region lies in the space of states, inputs or signals: "
                    f"{', '.join(quantities)}",
                    key_node,
                )
            return key

        def coordinates(mapping: Node, sub: str) -> tuple[tuple[str, float], ...]:
            return tuple(
                (component(k, kn), doc.number(vn, f"{where}.{sub}.{k}"))
                for k, kn, vn in doc.mapping(mapping, f"{where}.{sub}")
            )

        try:
            if kind == "box":
                axes = [(component(k, kn), *self.pair(vn, f"{where}.{k}"))
                        for k, kn, vn in doc.mapping(body, where)]
                return BoxRegion(tuple(axes))  # type: ignore[arg-type]
            if kind == "ball":
                b = doc.fields(body, where, ("center", "radius"), required=("center", "radius"))
                return BallRegion(coordinates(b["center"][1], "center"),
                                  doc.number(b["radius"][1], f"{where}.radius"))
            if kind == "halfspace":
                b = doc.fields(body, where, ("normal", "offset"), required=("normal", "offset"))
                return HalfspaceRegion(coordinates(b["normal"][1], "normal"),
                                       doc.number(b["offset"][1], f"{where}.offset"))
            b = doc.fields(body, where, ("over", "vertices"), required=("over", "vertices"))
            over = tuple(
                component(doc.string(n, f"{where}.over[{i}]"), n)
                for i, n in enumerate(doc.sequence(b["over"][1], f"{where}.over"))
            )
            vertices = tuple(
                tuple(doc.number(c, f"{where}.vertices[{i}][{j}]")
                      for j, c in enumerate(doc.sequence(v, f"{where}.vertices[{i}]")))
                for i, v in enumerate(doc.sequence(b["vertices"][1], f"{where}.vertices"))
            )
            return PolygonRegion(over, vertices)  # type: ignore[arg-type]
        except RegionError as error:
            raise self.err(f"{where}: {error.message}", _node_at(body, error.field)) from None

    def groups(
        self, entry: tuple[Node, Node] | None, model: Model, regions: Mapping[str, Region]
    ) -> dict[str, tuple[GroupItem, ...]]:
        if entry is None:
            return {}
        doc = self.doc
        raw: dict[str, object] = {}
        nodes: dict[str, Node] = {}
        for key, key_node, value_node in doc.mapping(entry[1], "groups"):
            self.check_region_name(key, key_node, "group")
            raw[key] = self.group_value(value_node, f"groups.{key}")
            nodes[key] = key_node if key in regions else value_node

        def located(message: str, path: tuple[str | int, ...]) -> SpecError:
            head = str(path[0])
            where = "groups." + head + "".join(f"[{p}]" for p in path[1:])
            return self.err(f"{where}: {message}", _node_at(nodes[head], path[1:]))

        return resolve_groups(raw, regions, located)

    def group_value(self, node: Node, what: str) -> object:
        """A group's list, as nested Python lists of names."""
        doc = self.doc
        if isinstance(node, SequenceNode):
            return [self.group_value(n, f"{what}[{i}]")
                    for i, n in enumerate(doc.sequence(node, what))]
        if isinstance(node, ScalarNode):
            return doc.string(node, what)
        raise self.err(
            f"{what} must be a region name, a group name or a list of them, got "
            f"{doc.describe(node, what)}",
            node,
        )

    # ------------------------------------------------------------------ design

    def pair(self, node: Node, what: str) -> tuple[float, float]:
        """A [lo, hi] list with lo <= hi."""
        doc = self.doc
        if not isinstance(node, SequenceNode):
            raise self.err(
                f"{what} must be a list [lo, hi], got {doc.describe(node, what)}", node
            )
        items = doc.sequence(node, what)
        if len(items) != 2:
            raise self.err(f"{what} must be a list [lo, hi] of two numbers, got {len(items)}",
                           node)
        lo = doc.number(items[0], f"{what}[0] (lo)")
        hi = doc.number(items[1], f"{what}[1] (hi)")
        if lo > hi:
            raise self.err(f"{what}: the box [{_fmt(lo)}, {_fmt(hi)}] is empty: lo > hi", node)
        return lo, hi

    def design(self, node: Node, model: Model, steps: int) -> Design:
        doc = self.doc
        entries = {key: (k, v) for key, k, v in doc.mapping(node, "design")}
        if "kind" not in entries:
            raise self.err(
                f"design is missing the required key 'kind' ({' or '.join(DESIGN_KINDS)})", node
            )
        kind = doc.choice(entries["kind"][1], "design.kind", DESIGN_KINDS)
        common = ("kind", "knot_every", "interpolation", "init")
        if kind == "tracking":
            f = doc.fields(
                node, "design", (*common, "bounds", "actuator_limits"),
                required=("kind", "bounds"),
                explain={"input_bounds": "a tracking design boxes every entry of theta with "
                         "'bounds' (input_bounds belongs to open-loop designs; actuator "
                         "limits of a tracking design are 'actuator_limits')"},
            )
        else:
            f = doc.fields(
                node, "design", (*common, "input_bounds"), required=("kind", "input_bounds"),
                explain={"bounds": "an open-loop design boxes each input with 'input_bounds' "
                         "('bounds' belongs to tracking designs)",
                         "actuator_limits": "an open-loop design's inputs are already boxed "
                         "by 'input_bounds'; actuator_limits saturate a tracking design's "
                         "feedback"},
            )
        knot_every = 1
        if "knot_every" in f:
            knot_every = doc.integer(f["knot_every"][1], "design.knot_every")
            if knot_every < 1:
                raise self.err(f"design.knot_every must be an integer >= 1, got {knot_every}",
                               f["knot_every"][1])
        interpolation = "hold"
        if "interpolation" in f:
            interpolation = doc.choice(f["interpolation"][1], "design.interpolation",
                                       INTERPOLATIONS)
        knots = knot_count(steps, knot_every, interpolation)
        n, m = len(model.states), len(model.inputs)

        bounds: tuple[float, float] | None = None
        input_bounds: dict[str, tuple[float, float]] = {}
        if kind == "tracking":
            bounds = self.pair(f["bounds"][1], "design.bounds")
            column_bounds = [bounds] * max(n, m)
        else:
            ib_node = f["input_bounds"][1]
            for key, key_node, value_node in doc.mapping(ib_node, "design.input_bounds"):
                if key not in model.inputs:
                    raise self.err(
                        f"unknown input '{key}' in design.input_bounds"
                        f"{did_you_mean(key, list(model.inputs))}; model '{model.id}' has "
                        f"inputs: {', '.join(model.inputs)}",
                        key_node,
                    )
                input_bounds[key] = self.pair(value_node, f"design.input_bounds.{key}")
            missing = [u for u in model.inputs if u not in input_bounds]
            if missing:
                raise self.err(
                    "design.input_bounds must box every input; missing: " + ", ".join(missing),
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
            init = doc.fields(f["init"][1], "design.init", tuple(shapes), explain=explain)
            for key, (_, value_node) in init.items():
                full, short, expected = shapes[key]
                given[key] = self.init_array(
                    value_node, f"design.init.{key}", full, short, expected,
                    bounds if kind == "tracking" else None, column_bounds,
                    "design.bounds" if kind == "tracking" else "design.input_bounds",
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
        f = doc.fields(entry[1], "exogenous", ("initial_state", "params", "disturbance"))
        states: dict[str, Box] = {}
        params: dict[str, Box] = {}
        disturbance: dict[str, Box] = {}
        if "initial_state" in f:
            for key, key_node, value_node in doc.mapping(f["initial_state"][1],
                                                         "exogenous.initial_state"):
                self.check_state(key, key_node, model, "exogenous.initial_state")
                if key in fixed_states:
                    line = fixed_states[key].start_mark.line + 1
                    raise self.err(
                        f"state '{key}' is both fixed by initial_state (line {line}) and "
                        "exogenous; give it in one place only",
                        key_node,
                    )
                states[key] = self.box(value_node, f"exogenous.initial_state.{key}")
        if "params" in f:
            for key, key_node, value_node in doc.mapping(f["params"][1], "exogenous.params"):
                self.check_param(key, key_node, model, "exogenous.params")
                params[key] = self.box(value_node, f"exogenous.params.{key}")
                for end in (params[key].lo, params[key].hi):
                    problem = model.param_problem(key, end)
                    if problem is not None:
                        raise self.err(f"exogenous.params.{key}: {problem}; the box "
                                       f"[{_fmt(params[key].lo)}, {_fmt(params[key].hi)}] "
                                       "leaves it", value_node)
        if "disturbance" in f:
            for key, key_node, value_node in doc.mapping(f["disturbance"][1],
                                                         "exogenous.disturbance"):
                if key not in model.disturbances:
                    if not model.disturbances:
                        raise self.err(f"model '{model.id}' has no disturbance inputs", key_node)
                    raise self.err(
                        f"unknown disturbance '{key}' in exogenous.disturbance"
                        f"{did_you_mean(key, list(model.disturbances))}; model '{model.id}' "
                        f"has: {', '.join(model.disturbances)}",
                        key_node,
                    )
                disturbance[key] = self.box(value_node, f"exogenous.disturbance.{key}",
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
        for key, key_node, value_node in self.doc.mapping(entry[1], "design.actuator_limits"):
            self.check_input(key, key_node, model, "design.actuator_limits")
            lo, hi = self.optional_pair(value_node, f"design.actuator_limits.{key}")
            out[key] = (-np.inf if lo is None else lo, np.inf if hi is None else hi)
        return {u: out[u] for u in model.inputs if u in out}

    def check_input(self, key: str, key_node: Node, model: Model, where: str) -> None:
        if key not in model.inputs:
            raise self.err(
                f"unknown input '{key}' in {where}{did_you_mean(key, list(model.inputs))}; "
                f"model '{model.id}' has inputs: {', '.join(model.inputs)}",
                key_node,
            )

    def optional_pair(self, node: Node, what: str) -> tuple[float | None, float | None]:
        """[lo, hi] where either side may be null (unbounded), not both; lo <= hi."""
        doc = self.doc
        if not isinstance(node, SequenceNode):
            raise self.err(f"{what} must be a list [lo, hi] (null for an open side), got "
                           f"{doc.describe(node, what)}", node)
        items = doc.sequence(node, what)
        if len(items) != 2:
            raise self.err(f"{what} must be a list [lo, hi] of two numbers (null for an open "
                           f"side), got {len(items)} entries", node)
        lo = None if doc.is_null(items[0]) else doc.number(items[0], f"{what}[0] (lo)")
        hi = None if doc.is_null(items[1]) else doc.number(items[1], f"{what}[1] (hi)")
        if lo is None and hi is None:
            raise self.err(f"{what}: both sides are null; give at least one bound", node)
        if lo is not None and hi is not None and lo > hi:
            raise self.err(f"{what}: the bounds [{_fmt(lo)}, {_fmt(hi)}] are empty: lo > hi",
                           node)
        return lo, hi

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
        for key, key_node, value_node in doc.mapping(entry[1], "constraints"):
            what = f"constraints.{key}"
            f = doc.fields(
                value_node, what, ("expr", "bounds", "window"), required=("expr", "bounds"),
                explain={"input": "actuator limits of a tracking design (saturation inside "
                         "the loop) go in design.actuator_limits; to bound the input the "
                         "controller commands, write expr: <input>"},
            )
            expr_node = f["expr"][1]
            text = doc.string(expr_node, f"{what}.expr")
            try:
                expr = parse_expression(text)
            except SpecError as error:
                raise doc.relocate(error, expr_node) from None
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
        f = doc.fields(entry[1], "cost", keys)
        weight = 0.0
        if "effort_weight" in f:
            node = f["effort_weight"][1]
            weight = doc.number(node, "cost.effort_weight")
            if weight < 0:
                raise self.err(f"cost.effort_weight must be >= 0, got {_fmt(weight)}", node)
        tables: dict[str, dict[str, float]] = {}
        for key in keys[1:]:
            tables[key] = {}
            if key not in f:
                continue
            names = model.inputs if key == "input_weights" else model.states
            noun = "input" if key == "input_weights" else "state"
            for name, name_node, value_node in doc.mapping(f[key][1], f"cost.{key}"):
                if name not in names:
                    raise self.err(
                        f"unknown {noun} '{name}' in cost.{key}{did_you_mean(name, list(names))}"
                        f"; model '{model.id}' has {noun}s: {', '.join(names)}",
                        name_node,
                    )
                value = doc.number(value_node, f"cost.{key}.{name}")
                if key != "state_targets" and value < 0:
                    raise self.err(f"cost.{key}.{name} must be >= 0, got {_fmt(value)}",
                                   value_node)
                tables[key][name] = value
        if "state_targets" in f:
            weighted = {*tables["state_weights"], *tables["terminal_weights"]}
            for name, name_node, _ in doc.mapping(f["state_targets"][1], "cost.state_targets"):
                if name not in weighted:
                    raise self.err(
                        f"cost.state_targets.{name} has no weight: give '{name}' a weight in "
                        "cost.state_weights or cost.terminal_weights", name_node)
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
                out[key] = checks[PLANNER_KEYS[key]](f[key][1], f"planner.{key}")
                limit = SEED_MAX if key == "seed" else COUNTS.get(key)
                if limit is not None and isinstance(out[key], int) and out[key] > limit:
                    raise self.err(f"planner.{key} is {out[key]:,}, above the limit of "
                                   f"{limit:,}", f[key][1])
        if "smoothing" in out:
            try:
                check_smoothing(float(out["smoothing"]), "planner.smoothing")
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

    def _bounded(self, value: float, node: Node, what: str, least: float, expected: str):
        if value < least:
            raise self.err(f"{what} must be {expected}, got {_fmt(value)}", node)
        return value

    def _positive(self, value: float, node: Node, what: str) -> float:
        if not value > 0:
            raise self.err(f"{what} must be a positive number, got {_fmt(value)}", node)
        return value


__all__ = ["load_mission", "parse_mission"]
