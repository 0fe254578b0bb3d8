"""Reading signals, named formulas, the spec, regions and groups of a mission file."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from yaml.nodes import Node, ScalarNode, SequenceNode

from ..dynamics.base import Model
from ..errors import SpecError, did_you_mean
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
from ._reading import (
    ReaderBase,
    _expression_names,
    _formula_names,
    _intervals,
    _node_at,
    _Parsed,
)


class FormulaSections(ReaderBase):
    """The formulas sections of the mission reader."""

    def signals(
        self, entry: tuple[Node, Node] | None, model: Model
    ) -> tuple[dict[str, ast.Expr], dict[str, str]]:
        doc = self.doc
        if entry is None:
            return {}, {}
        entries = doc.mapping(entry[1], f"{self.prefix}signals")
        declared = {key for key, _, _ in entries}
        base = [*model.states, *model.inputs, "t"]
        exprs: dict[str, ast.Expr] = {}
        texts: dict[str, str] = {}
        for key, key_node, value_node in entries:
            self.check_new_name(key, key_node, model, "signal")
            value_node, text = self.stl_text(value_node, f"{self.prefix}signals.{key}")
            try:
                expr = parse_expression(text)
            except SpecError as error:
                raise doc.relocate(error, value_node) from None
            expr = self.agent_expression(expr, value_node)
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
            return parse_formula_with(text, self.region_table, self.group_table, resolve=False,
                                      agents=self.agent_table)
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
            text_node, text = self.stl_text(value_node, f"formulas.{key}")
            out[key] = _Parsed(key, text_node, text, self.parse_formula(text_node, text))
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
        own = dict.fromkeys(n for a in self.agent_table.values() for n in a.local_names)
        quantities = [*model.states, *model.inputs, *signals, *own]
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
            if key in self.agent_table:
                raise self.err(f"region name '{key}' is an agent's name; choose another name",
                               key_node)
            out[key] = self.region(key, value_node, quantities)
        return out

    def check_region_name(self, key: str, key_node: Node, what: str) -> None:
        """Region and group names are written in spec text, so they must be names there."""
        self.check_identifier(key, key_node, what)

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
                return BoxRegion(tuple(axes))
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

        return resolve_groups(raw, regions, located, agents=self.agent_table)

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
