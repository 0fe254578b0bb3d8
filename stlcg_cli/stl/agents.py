"""Agents of a fleet mission as the spec language sees them: qualified names and ``dist``.

A fleet mission (an ``agents:`` block) has one product model whose quantities are named
``agent.quantity`` (``r1.px``). The language addresses them so, or through a quantified
variable bound to an agent (``a.px`` inside ``forall a in robots: ...``); ``dist(a, b)`` is
the Euclidean distance between two agents' positions. This module rewrites expressions into
plain ones over the qualified names: ``a.px`` becomes ``r1.px`` and ``dist(a, b)`` becomes
``norm(r1.px - r2.px, r1.py - r2.py)`` (``abs(...)`` for a one-dimensional position). Every
node made carries the span of the text it came from.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Protocol

from ..errors import did_you_mean
from . import ast
from ._spans import ErrorFn

#: The separator of a qualified name: ``agent.quantity``.
SEPARATOR = "."


class AgentLike(Protocol):
    """What the language needs to know of an agent."""

    @property
    def name(self) -> str: ...

    @property
    def local_names(self) -> tuple[str, ...]:
        """The agent's own quantities (states, inputs, its signals), unqualified."""
        ...

    @property
    def position(self) -> tuple[str, ...]:
        """The quantities ``dist`` measures between (unqualified), e.g. ``("px", "py")``."""
        ...

    @property
    def kind(self) -> str:
        """What the agent is, for messages (its model's id)."""
        ...


@dataclass(frozen=True)
class AgentInfo:
    """An agent for :func:`~stlcg_cli.stl.parser.parse_formula` (``agents=``): its name, its
    own quantities and the ones ``dist`` measures between."""

    name: str
    local_names: tuple[str, ...]
    position: tuple[str, ...] = ()
    kind: str = "agent"


#: What a mission passes for its agents: name -> agent.
Agents = Mapping[str, AgentLike]


def qualified(agent: str, name: str) -> str:
    """``agent.name``."""
    return f"{agent}{SEPARATOR}{name}"


def default_position(names: tuple[str, ...]) -> tuple[str, ...]:
    """The position quantities of a model with these states: px, py, pz where present, else
    x, y (a unicycle's), else none."""
    found = tuple(n for n in ("px", "py", "pz") if n in names)
    return found or tuple(n for n in ("x", "y") if n in names)


def rename(expr: ast.Expr, mapping: Mapping[str, str]) -> ast.Expr:
    """The expression with each Name in ``mapping`` renamed (spans kept)."""
    if isinstance(expr, ast.Name):
        new = mapping.get(expr.name)
        return expr if new is None else ast.Name(new, expr.span)
    if isinstance(expr, ast.Negate):
        operand = rename(expr.operand, mapping)
        return expr if operand is expr.operand else ast.Negate(operand, expr.span)
    if isinstance(expr, ast.BinaryOp):
        left, right = rename(expr.left, mapping), rename(expr.right, mapping)
        if left is expr.left and right is expr.right:
            return expr
        return ast.BinaryOp(expr.op, left, right, expr.span)
    if isinstance(expr, ast.Call):
        args = tuple(rename(a, mapping) for a in expr.args)
        if all(a is b for a, b in zip(args, expr.args)):
            return expr
        return dataclasses.replace(expr, args=args)
    return expr


def local_mapping(agent: AgentLike) -> dict[str, str]:
    """Each of the agent's own quantities -> its qualified name."""
    return {n: qualified(agent.name, n) for n in agent.local_names}


class ExpressionRewriter:
    """Rewrites agent references in expressions (see the module docstring).

    ``bound(name)`` gives the value a quantified variable is bound to (an agent's name, a
    region's name or a list), or None when ``name`` is not a variable in scope.
    """

    def __init__(self, agents: Agents, error: ErrorFn) -> None:
        self.agents = agents
        self.error = error

    def expression(self, expr: ast.Expr, env: Mapping[str, object]) -> ast.Expr:
        if isinstance(expr, ast.Name):
            return self.name(expr, env)
        if isinstance(expr, ast.Negate):
            operand = self.expression(expr.operand, env)
            return expr if operand is expr.operand else ast.Negate(operand, expr.span)
        if isinstance(expr, ast.BinaryOp):
            left, right = self.expression(expr.left, env), self.expression(expr.right, env)
            if left is expr.left and right is expr.right:
                return expr
            return ast.BinaryOp(expr.op, left, right, expr.span)
        if isinstance(expr, ast.Call):
            if expr.function == "dist":
                return self.dist(expr, env)
            args = tuple(self.expression(a, env) for a in expr.args)
            if all(a is b for a, b in zip(args, expr.args)):
                return expr
            return dataclasses.replace(expr, args=args)
        return expr

    # ------------------------------------------------------------------ names
    def agent_of(self, name: str, span: ast.Span | None, env: Mapping[str, object],
                 what: str) -> AgentLike:
        """The agent ``name`` stands for: an agent, or a variable bound to one."""
        value = env.get(name, name)
        if isinstance(value, str) and value in self.agents:
            return self.agents[value]
        if name in env:
            shown = f"region '{value}'" if isinstance(value, str) else (
                f"a list of {len(value)} items" if isinstance(value, tuple) else repr(value))
            raise self.error(f"'{name}' is bound to {shown}, not an agent ({what})", span)
        if not self.agents:
            raise self.error(f"'{name}' is not an agent: this mission has none ({what} needs "
                             "an agents: block)", span)
        known = [*self.agents, *(k for k, v in env.items() if v in self.agents)]
        raise self.error(f"unknown agent '{name}'{did_you_mean(name, known)} ({what}); "
                         f"agents: {', '.join(self.agents)}", span)

    def name(self, node: ast.Name, env: Mapping[str, object]) -> ast.Name:
        head, dot, tail = node.name.partition(SEPARATOR)
        if not dot:
            value = env.get(node.name, node.name)
            if isinstance(value, str) and value in self.agents:
                raise self.error(
                    f"'{node.name}' is an agent, not a signal: address its quantities as "
                    f"{node.name}.{self.agents[value].local_names[0]}"
                    if self.agents[value].local_names else f"'{node.name}' is an agent",
                    node.span)
            return node
        if head not in env and head not in self.agents and not self.agents:
            return node  # no agents: an unknown signal, reported where signals are checked
        agent = self.agent_of(head, node.span, env, f"in '{node.name}'")
        if tail not in agent.local_names:
            raise self.error(
                f"agent '{agent.name}' ({agent.kind}) has no '{tail}'"
                f"{did_you_mean(tail, list(agent.local_names))}; it has: "
                f"{', '.join(agent.local_names)}", node.span)
        full = qualified(agent.name, tail)
        return node if full == node.name else ast.Name(full, node.span)

    # ------------------------------------------------------------------ dist
    def dist(self, node: ast.Call, env: Mapping[str, object]) -> ast.Expr:
        span = node.span
        pair = []
        for arg in node.args:
            name = arg.name if isinstance(arg, ast.Name) else ""
            pair.append(self.agent_of(name, getattr(arg, "span", span), env, "dist()"))
        a, b = pair
        if a.name == b.name:
            raise self.error(f"dist() of agent '{a.name}' to itself is always 0", span)
        for agent in (a, b):
            if not agent.position:
                raise self.error(f"agent '{agent.name}' ({agent.kind}) has no position for "
                                 "dist(): give it one with agents.NAME.position", span)
        if len(a.position) != len(b.position):
            raise self.error(
                f"dist() needs positions of one dimension: agent '{a.name}' has "
                f"{', '.join(a.position)} and agent '{b.name}' has {', '.join(b.position)}",
                span)
        diffs: tuple[ast.Expr, ...] = tuple(
            ast.BinaryOp("-", ast.Name(qualified(a.name, p), span),
                         ast.Name(qualified(b.name, q), span), span)
            for p, q in zip(a.position, b.position))
        if len(diffs) == 1:
            return ast.Call("abs", diffs, span)
        return ast.Call("norm", diffs, span)
