"""The mission reader's shared parts: section names and limits, helpers, located errors."""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from ..errors import SpecError
from ..stl import ast
from ..stl.parser import (
    parse_expression,
)
from ..stl.regions import (
    GroupItem,
    Region,
)
from .yamlnodes import Document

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


class ReaderBase:
    """Reads one composed mission document; the sections are mixins over this base."""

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
