"""Reading the ``agents:`` block of a fleet mission into one product model and its sections.

Each agent is read with the same section readers as a one-agent mission (dynamics, initial
state, signals, design, exogenous, cost, constraints), over its own model's names, with
messages that say where (``agents.r1.design.input_bounds``). The fleet is then one ordinary
mission: its model is the agents' product (``dynamics.product``), whose quantities are the
agents' own, qualified (``r1.px``), and every section is the agents' sections side by side,
renamed so.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from yaml.nodes import MappingNode, Node, ScalarNode

from ..dynamics.base import Model
from ..dynamics.product import product_model
from ..stl import ast
from ..stl.agents import default_position, qualified, rename
from ._reading import AGENT_KEYS, AGENT_REQUIRED, ReaderBase, _fmt
from .model import Agent, Box, Constraint, Cost, Design, Exogenous

#: Keys written in an agent that belong elsewhere.
_AGENT_EXPLAIN = {
    "model": "an agent's model goes under its dynamics: {model: ..., params: ...}",
    "formulas": "formulas belong to the whole mission (top-level formulas:), over qualified "
    "names such as r1.px",
    "spec": "the spec belongs to the whole mission (top-level spec:)",
    "regions": "regions belong to the whole mission; a region over px, py is tested for "
    "each agent it is used with",
    "planner": "the planner's settings belong to the whole mission (top-level planner:)",
}


@dataclass
class _Read:
    """One agent as its block says it, in its own names."""

    agent: Agent
    node: Node
    fixed: dict[str, float]
    signals: dict[str, ast.Expr]
    signal_texts: dict[str, str]
    design: Design
    design_node: Node
    exogenous: Exogenous
    cost: Cost
    cost_node: Node | None
    effort_node: Node | None  # the agent's cost.effort_weight, where given
    constraints: dict[str, Constraint]


@dataclass
class Fleet:
    """The agents of a fleet mission as one: the product model and each section joined, in
    qualified names (the top-level cost and constraints are joined in later)."""

    model: Model
    params: dict[str, float]
    agents: dict[str, Agent]
    fixed: dict[str, float]
    signals: dict[str, ast.Expr]
    signal_texts: dict[str, str]
    design: Design
    exogenous: Exogenous
    #: (agent, its cost in qualified names, its cost node, its effort_weight node)
    costs: list[tuple[str, Cost, Node | None, Node | None]] = field(default_factory=list)
    constraints: dict[str, Constraint] = field(default_factory=dict)


class AgentSections(ReaderBase):
    """The ``agents:`` section of the mission reader (its section methods come from the other
    mixins of the reader)."""

    # the other sections' readers, which the reader joins with this one
    def dynamics(self, node: Node) -> tuple[Model, dict[str, float]]:
        raise NotImplementedError

    def initial_state(self, entry: tuple[Node, Node] | None, model: Model
                      ) -> tuple[dict[str, float], dict[str, Node]]:
        raise NotImplementedError

    def signals(self, entry: tuple[Node, Node] | None, model: Model
                ) -> tuple[dict[str, ast.Expr], dict[str, str]]:
        raise NotImplementedError

    def design(self, node: Node, model: Model, steps: int) -> Design:
        raise NotImplementedError

    def exogenous(self, entry: tuple[Node, Node] | None, model: Model,
                  fixed_states: Mapping[str, Node]) -> Exogenous:
        raise NotImplementedError

    def cost(self, entry: tuple[Node, Node] | None, model: Model) -> Cost:
        raise NotImplementedError

    def constraints(self, entry: tuple[Node, Node] | None, model: Model,
                    signals: Mapping[str, ast.Expr], dt: float, steps: int
                    ) -> dict[str, Constraint]:
        raise NotImplementedError

    # ------------------------------------------------------------------ the block
    def agents(self, node: Node, dt: float, steps: int) -> Fleet:
        """``agents: {NAME: {dynamics, design, ...}, ...}``."""
        doc = self.doc
        entries = doc.mapping(node, "agents")
        if not entries:
            raise self.err("agents: needs at least one agent, e.g. r1: {dynamics: {model: "
                           "single-integrator}, design: {...}}", node)
        read: list[_Read] = []
        for key, key_node, value_node in entries:
            self.check_identifier(key, key_node, "agent")
            if key == "t":
                raise self.err("agent name 't' is taken: t is the time signal", key_node)
            read.append(self.agent(key, value_node, dt, steps))
        return self.join(read)

    def agent(self, name: str, node: Node, dt: float, steps: int) -> _Read:
        doc = self.doc
        what = f"agents.{name}"
        f = doc.fields(node, what, AGENT_KEYS, required=AGENT_REQUIRED, explain=_AGENT_EXPLAIN)
        self.prefix = what + "."
        try:
            model, params = self.dynamics(f["dynamics"][1])
            fixed, fixed_nodes = self.initial_state(f.get("initial_state"), model)
            signals, texts = self.signals(f.get("signals"), model)
            position = self.position(f.get("position"), model, signals)
            design = self.design(f["design"][1], model, steps)
            exogenous = self.exogenous(f.get("exogenous"), model, fixed_nodes)
            cost = self.cost(f.get("cost"), model)
            constraints = self.constraints(f.get("constraints"), model, signals, dt, steps)
        finally:
            self.prefix = ""
        effort_node = None
        if "cost" in f and isinstance(f["cost"][1], MappingNode):
            effort_node = next((v for k, _, v in doc.mapping(f["cost"][1], f"{what}.cost")
                                if k == "effort_weight"), None)
        all_params = {k: float(v) for k, v in model.params.items()}
        all_params.update(params)
        agent = Agent(
            name=name,
            model=model,
            params=all_params,
            local_names=(*model.states, *model.inputs, *signals),
            position=position,
            states=tuple(qualified(name, s) for s in model.states),
            inputs=tuple(qualified(name, u) for u in model.inputs),
        )
        cost_node = f["cost"][1] if "cost" in f else None
        return _Read(agent, node, fixed, signals, texts, design, f["design"][1], exogenous,
                     cost, cost_node, effort_node, constraints)

    def position(self, entry: tuple[Node, Node] | None, model: Model,
                 signals: Mapping[str, ast.Expr]) -> tuple[str, ...]:
        """``position: [px, py]``: what dist() measures and plots draw; by default the model's
        px, py, pz (x, y for a unicycle)."""
        if entry is None:
            return default_position(model.states)
        doc = self.doc
        what = f"{self.prefix}position"
        known = [*model.states, *signals]
        out: list[str] = []
        items = doc.sequence(entry[1], what)
        if not items:
            raise self.err(f"{what} needs at least one state, e.g. [px, py]", entry[1])
        for i, item in enumerate(items):
            name = doc.string(item, f"{what}[{i}]")
            if name not in known:
                from ..errors import did_you_mean

                raise self.err(f"unknown state '{name}' in {what}{did_you_mean(name, known)}; "
                               f"model '{model.id}' has states: {', '.join(model.states)}", item)
            if name in out:
                raise self.err(f"{what} names '{name}' twice", item)
            out.append(name)
        return tuple(out)

    # ------------------------------------------------------------------ joined
    def join(self, read: Sequence[_Read]) -> Fleet:
        members = [(r.agent.name, r.agent.model) for r in read]
        product = product_model(members)
        params = {qualified(r.agent.name, k): v for r in read for k, v in r.agent.params.items()}
        fixed = {qualified(r.agent.name, k): v for r in read for k, v in r.fixed.items()}
        signals: dict[str, ast.Expr] = {}
        texts: dict[str, str] = {}
        for r in read:
            mapping = {n: qualified(r.agent.name, n)
                       for n in (*r.agent.model.states, *r.agent.model.inputs)}
            for key, expr in r.signals.items():
                signals[qualified(r.agent.name, key)] = rename(expr, mapping)
                texts[qualified(r.agent.name, key)] = r.signal_texts[key]
        fleet = Fleet(
            model=product,
            params=params,
            agents={r.agent.name: r.agent for r in read},
            fixed=fixed,
            signals=signals,
            signal_texts=texts,
            design=self.joined_design(read),
            exogenous=_joined_exogenous(read),
        )
        for r in read:
            fleet.costs.append((r.agent.name, _qualified_cost(r.cost, r.agent.name),
                                r.cost_node, r.effort_node))
            mapping = {n: qualified(r.agent.name, n) for n in r.agent.local_names}
            for key, c in r.constraints.items():
                name = qualified(r.agent.name, key)
                fleet.constraints[name] = Constraint(
                    name=name, expr=rename(c.expr, mapping), text=c.text, lo=c.lo, hi=c.hi,
                    first=c.first, last=c.last, window=c.window, line=c.line, column=c.column)
        return fleet

    def joined_design(self, read: Sequence[_Read]) -> Design:
        """The agents' designs side by side: one kind, one knot grid; inputs (open-loop) or
        references (tracking) concatenated agent by agent; a tracking fleet's gain
        block-diagonal (``Design.entry_bounds``)."""
        first = read[0]
        for r in read[1:]:
            for key, mine, theirs in (("kind", r.design.kind, first.design.kind),
                                      ("knot_every", r.design.knot_every,
                                       first.design.knot_every),
                                      ("interpolation", r.design.interpolation,
                                       first.design.interpolation)):
                if mine != theirs:
                    raise self.err(
                        f"agents.{r.agent.name}.design.{key} is {mine}, but agent "
                        f"'{first.agent.name}' has {theirs}: a fleet's agents share one "
                        f"design kind and one knot grid", _value(r.design_node, key))
        d0 = first.design
        limits = {qualified(r.agent.name, u): lim for r in read
                  for u, lim in r.design.actuator_limits.items()}
        if d0.kind == "open-loop":
            return Design(
                kind="open-loop",
                input_bounds={qualified(r.agent.name, u): b for r in read
                              for u, b in r.design.input_bounds.items()},
                knot_every=d0.knot_every,
                interpolation=d0.interpolation,
                init={"u": _frozen(np.concatenate([r.design.init["u"] for r in read], axis=1))},
            )
        n = sum(len(r.agent.model.states) for r in read)
        m = sum(len(r.agent.model.inputs) for r in read)
        K = np.zeros((m, n))
        K_lo, K_hi = np.zeros((m, n)), np.zeros((m, n))
        u_lo, u_hi, x_lo, x_hi = [], [], [], []
        row = col = 0
        for r in read:
            lo, hi = r.design.bounds if r.design.bounds is not None else (-np.inf, np.inf)
            mi, ni = len(r.agent.model.inputs), len(r.agent.model.states)
            K[row:row + mi, col:col + ni] = r.design.init["K"]
            K_lo[row:row + mi, col:col + ni] = lo
            K_hi[row:row + mi, col:col + ni] = hi
            u_lo += [lo] * mi
            u_hi += [hi] * mi
            x_lo += [lo] * ni
            x_hi += [hi] * ni
            row, col = row + mi, col + ni
        bounds = (min(u_lo + x_lo), max(u_hi + x_hi))
        return Design(
            kind="tracking",
            bounds=bounds,
            knot_every=d0.knot_every,
            interpolation=d0.interpolation,
            init={"K": _frozen(K),
                  "u_ref": _frozen(np.concatenate([r.design.init["u_ref"] for r in read],
                                                  axis=1)),
                  "x_ref": _frozen(np.concatenate([r.design.init["x_ref"] for r in read],
                                                  axis=1))},
            actuator_limits=limits,
            entry_bounds={"K": (K_lo, K_hi),
                          "u_ref": (np.asarray(u_lo), np.asarray(u_hi)),
                          "x_ref": (np.asarray(x_lo), np.asarray(x_hi))},
        )

    def joined_cost(self, fleet: Fleet, top: Cost, top_node: Node | None) -> Cost:
        """The fleet's cost: the top-level cost (qualified names) and each agent's, term by
        term; the L1 effort has one weight for the whole fleet."""
        weight = top.effort_weight
        weight_from = "the mission's cost" if top_node is not None else None
        tables: dict[str, dict[str, float]] = {
            "state_weights": dict(top.state_weights), "state_targets": dict(top.state_targets),
            "input_weights": dict(top.input_weights),
            "terminal_weights": dict(top.terminal_weights)}
        for name, cost, cost_node, effort_node in fleet.costs:
            if effort_node is not None:
                if weight_from is not None and cost.effort_weight != weight:
                    raise self.err(
                        f"agents.{name}.cost.effort_weight is {_fmt(cost.effort_weight)}, but "
                        f"{weight_from} gives {_fmt(weight)}: the L1 effort has one weight "
                        "for the whole fleet (give it once, in the mission's cost)",
                        effort_node)
                weight, weight_from = cost.effort_weight, f"agent '{name}'"
            for key, table in tables.items():
                for component, value in getattr(cost, key).items():
                    if component in table:
                        local = component.split(".", 1)[1]
                        raise self.err(
                            f"agents.{name}.cost.{key}.{local} is given in the mission's cost "
                            f"too (as {component}); give it once", cost_node)
                    table[component] = value
        return Cost(effort_weight=weight, **tables)


def _value(node: Node, key: str) -> Node:
    """The value node of ``key`` in a mapping node (the mapping itself if absent)."""
    if isinstance(node, MappingNode):
        for k, v in node.value:
            if isinstance(k, ScalarNode) and k.value == key:
                return v
    return node


def _frozen(arr: np.ndarray) -> np.ndarray:
    out = np.array(arr, dtype=float)
    out.setflags(write=False)
    return out


def _joined_exogenous(read: Sequence[_Read]) -> Exogenous:
    def joined(field_name: str) -> dict[str, Box]:
        return {qualified(r.agent.name, k): box for r in read
                for k, box in getattr(r.exogenous, field_name).items()}

    return Exogenous(initial_state=joined("initial_state"), params=joined("params"),
                     disturbance=joined("disturbance"))


def _qualified_cost(cost: Cost, agent: str) -> Cost:
    def q(table: Mapping[str, float]) -> dict[str, float]:
        return {qualified(agent, k): v for k, v in table.items()}

    return Cost(effort_weight=cost.effort_weight, state_weights=q(cost.state_weights),
                state_targets=q(cost.state_targets), input_weights=q(cost.input_weights),
                terminal_weights=q(cost.terminal_weights))
