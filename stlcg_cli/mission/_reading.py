"""The mission reader's shared parts: section names and limits, helpers, located errors."""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from ..dynamics.base import Model
from ..errors import SpecError, did_you_mean
from ..stl import ast
from ..stl.agents import ExpressionRewriter
from ..stl.parser import (
    parse_expression,
)
from ..stl.regions import (
    GroupItem,
    Region,
)
from .model import Agent
from .yamlnodes import Document

TOP_LEVEL = (
    "name",
    "description",
    "dynamics",
    "time",
    "agents",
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
#: A fleet mission (``agents:``) has its dynamics and designs per agent.
FLEET_REQUIRED = ("name", "time", "agents", "spec")
#: What an agent of ``agents:`` holds; the sections mean what they mean at the top level of a
#: one-agent mission, over the agent's own names.
AGENT_KEYS = ("dynamics", "position", "initial_state", "signals", "design", "exogenous",
              "cost", "constraints")
AGENT_REQUIRED = ("dynamics", "design")
#: Top-level sections that an agent holds instead, in a fleet mission.
PER_AGENT = ("dynamics", "design", "initial_state", "exogenous")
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
    "counterexamples": "int>=1",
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
    "bound_time_limit": "number>0",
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
        #: What the messages of a section read inside an agent say before its keys
        #: (``agents.r1.``); empty at the top level.
        self.prefix = ""
        #: A fleet mission's agents (read before everything else that names them).
        self.agent_table: dict[str, Agent] = {}
        #: Models by (id, discretisation), each built once, so that agents of one model
        #: share one object (the product model groups them by it).
        self.models: dict[tuple[str, str], Model] = {}

    # ------------------------------------------------------------------ located errors

    def err(self, message: str, node: Node | None) -> SpecError:
        return self.doc.error(message, node)

    def err_in_string(self, message: str, node: ScalarNode, span: ast.Span | None) -> SpecError:
        """An error at a position (span) inside a spec string, placed in the file."""
        if span is None:
            return self.err(message, node)
        return self.doc.relocate(SpecError(message, line=span.line, column=span.column), node)

    def agent_expression(self, expr: ast.Expr, node: ScalarNode) -> ast.Expr:
        """An expression of a signal or constraint with agent references made qualified names
        (``dist(r1, r2)``, see ``stl.agents``); inside an agent's own sections they are
        refused (those read the agent's own names)."""
        if self.prefix:
            for n in _expression_names(expr):
                if "." in n.name:
                    raise self.err_in_string(
                        f"'{n.name}' names an agent's quantity: inside {self.prefix[:-1]} "
                        "write the agent's own names; quantities of other agents belong in "
                        "the mission's top-level signals and constraints", node, n.span)
        rewriter = ExpressionRewriter(
            {} if self.prefix else self.agent_table,
            lambda message, span: self.err_in_string(message, node, span))
        return rewriter.expression(expr, {})

    def stl_text(self, node: Node, what: str) -> tuple[ScalarNode, str]:
        """A string of STL text and its scalar node (errors inside the text are placed in it)."""
        text = self.doc.string(node, what)
        if not isinstance(node, ScalarNode):  # doc.string accepts scalars only
            raise self.err(f"{what} must be a string", node)
        return node, text

    # ------------------------------------------------------------------ names

    def check_identifier(self, key: str, key_node: Node, what: str) -> None:
        """A name written in spec text must be a name there: an identifier, not a keyword."""
        if not _IDENTIFIER.fullmatch(key):
            raise self.err(
                f"{what} name '{key}' is not a valid name (letters, digits and _, not "
                "starting with a digit)",
                key_node,
            )
        if _is_keyword(key):
            raise self.err(f"{what} name '{key}' is a keyword of the STL language", key_node)

    def check_new_name(self, key: str, key_node: Node, model: Model, what: str) -> None:
        """A name the mission defines (a signal or formula) must be usable in STL text."""
        self.check_identifier(key, key_node, what)
        if key == "t":
            raise self.err(f"{what} name 't' is taken: t is the time signal", key_node)
        if not self.prefix and key in self.agent_table:
            raise self.err(f"{what} name '{key}' is an agent's name; choose another name",
                           key_node)
        if not self.prefix and what == "signal" and any(
                key in a.local_names for a in self.agent_table.values()):
            raise self.err(f"signal name '{key}' is an agent's own quantity too (regions over "
                           "it are tested per agent); choose another name", key_node)
        for kind, names in (("state", model.states), ("input", model.inputs)):
            if key in names:
                raise self.err(
                    f"{what} name '{key}' shadows the {kind} '{key}' of model '{model.id}'; "
                    "choose another name",
                    key_node,
                )

    def check_state(self, key: str, key_node: Node, model: Model, where: str) -> None:
        if key not in model.states:
            raise self.err(
                f"unknown state '{key}' in {where}{did_you_mean(key, list(model.states))}; "
                f"model '{model.id}' has states: {', '.join(model.states)}",
                key_node,
            )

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

    def check_input(self, key: str, key_node: Node, model: Model, where: str) -> None:
        if key not in model.inputs:
            raise self.err(
                f"unknown input '{key}' in {where}{did_you_mean(key, list(model.inputs))}; "
                f"model '{model.id}' has inputs: {', '.join(model.inputs)}",
                key_node,
            )

    # ------------------------------------------------------------------ [lo, hi] pairs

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
