"""Replace regions and quantifiers by plain formulas: predicates, conjunctions, disjunctions.

``inside(r)`` becomes ``signed_distance(r) >= 0`` and ``outside(r)`` becomes
``signed_distance(r) <= 0`` (see :mod:`.regions`); ``forall x in D: body`` becomes the
conjunction of ``body`` with ``x`` bound to each item of the list ``D`` in turn, ``exists`` the
disjunction; ``forall x, y in D`` binds every unordered pair of distinct items instead.

In a fleet mission (``agents``), list items may be agents. A variable bound to an agent
addresses its quantities (``a.px``, see :mod:`.agents`), and a region over an agent's own
quantities (``px``, ``py``) is tested for the agent of the innermost quantifier that bound
one (``forall a in robots: F inside(goal)``), or for the agent named by a second argument
(``inside(goal, r1)``). Every node made carries the span of the source text it came from.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Callable, Collection, Mapping, Sequence
from typing import Any

from ..errors import SpecError, did_you_mean
from . import ast
from ._spans import ErrorFn
from .agents import Agents, ExpressionRewriter, qualified, rename
from .regions import GroupItem, Region, RegionError, region_from_mapping


def make_regions(regions: Mapping[str, object] | None) -> dict[str, Region]:
    """Region objects by name; plain mappings are read in the mission file's form."""
    out: dict[str, Region] = {}
    for name, value in (regions or {}).items():
        if isinstance(value, Mapping):
            try:
                value = region_from_mapping(value)
            except RegionError as error:
                raise SpecError(f"region '{name}': {error.message}") from None
        out[str(name)] = value  # type: ignore[assignment]
    return out


def resolve_groups(
    groups: Mapping[str, object] | None,
    regions: Mapping[str, Region],
    error: Callable[[str, tuple[str | int, ...]], SpecError] | None = None,
    agents: Collection[str] = (),
) -> dict[str, tuple[GroupItem, ...]]:
    """Groups as nested tuples of region (and agent) names, group names replaced by their
    lists.

    ``error(message, path)`` makes the exception for a problem at ``path`` (the group's name,
    then list indices); by default an unlocated SpecError naming the path. ``agents`` are the
    names of a fleet mission's agents, which groups may list too.
    """
    raw = dict(groups or {})

    def fail(message: str, path: tuple[str | int, ...]) -> SpecError:
        if error is not None:
            return error(message, path)
        where = "".join(f"[{p}]" for p in path[1:])
        return SpecError(f"group '{path[0]}'{where}: {message}")

    for name in raw:
        if name in regions:
            raise fail(f"'{name}' is both a region and a group; give them different names",
                       (name,))
        if name in agents:
            raise fail(f"'{name}' is both an agent and a group; give them different names",
                       (name,))
    done: dict[str, tuple[GroupItem, ...]] = {}
    on_path: list[str] = []

    def item(value: object, path: tuple[str | int, ...]) -> GroupItem:
        if isinstance(value, str):
            if value in regions or value in agents:
                return value
            if value in raw:
                return group(value, path)
            hint = did_you_mean(value, [*regions, *raw, *agents])
            listed = f"; agents: {', '.join(agents)}" if agents else ""
            raise fail(f"unknown {'region, agent' if agents else 'region'} or group "
                       f"'{value}'{hint}; regions: {', '.join(regions) or 'none'}{listed}", path)
        if isinstance(value, Sequence):
            return tuple(item(v, (*path, i)) for i, v in enumerate(value))
        raise fail(f"a group holds region names, group names and lists, got {value!r}", path)

    def group(name: str, path: tuple[str | int, ...]) -> tuple[GroupItem, ...]:
        if name in done:
            return done[name]
        if name in on_path:
            cycle = " -> ".join([*on_path[on_path.index(name):], name])
            raise fail(f"groups may not contain themselves: {cycle}", path)
        value = raw[name]
        if isinstance(value, str) or not isinstance(value, Sequence):
            raise fail("a group is a list, e.g. [hazard, wall]", (name,))
        on_path.append(name)
        out = tuple(item(v, (name, i)) for i, v in enumerate(value))
        on_path.pop()
        done[name] = out
        return out

    for name in raw:
        group(name, (name,))
    return done


def desugar(
    node: object,
    regions: Mapping[str, Region],
    groups: Mapping[str, tuple[GroupItem, ...]],
    error: ErrorFn,
    agents: Agents | None = None,
) -> ast.Formula:
    """The formula with every region test and quantifier expanded, and (in a fleet mission)
    every agent reference made a qualified name (see the module docstring).

    Each outermost quantifier's expansion is counted first, without building it: more than
    ``limits.EXPANSION_NODES`` nodes in all is a located error before any is made.
    """
    return _flatten(_Expander(regions, groups, error, agents or {}).formula(node, {}, ()))


#: The agents bound by the innermost quantifier that bound any (whose coordinates a region
#: over an agent's own quantities is tested with).
Scope = tuple[str, ...]


class _Expander:
    def __init__(
        self,
        regions: Mapping[str, Region],
        groups: Mapping[str, tuple[GroupItem, ...]],
        error: ErrorFn,
        agents: Agents,
    ) -> None:
        self.regions = regions
        self.groups = groups
        self.error = error
        self.agents = agents
        self.rewriter = ExpressionRewriter(agents, error)
        #: Every agent's own quantities: a region over any of them is tested per agent.
        self.local_names = {n for a in agents.values() for n in a.local_names}
        self.counted = False  # inside a quantifier whose expansion was counted
        self.spent = 0  # nodes the counted expansions produce
        self.sizes: dict[int | str, int] = {}  # tree sizes: leaves by id, regions by name

    def formula(self, node: object, env: Mapping[str, GroupItem], scope: Scope
                ) -> ast.Formula:
        if isinstance(node, ast.RegionTest):
            return self.region_test(node, env, scope)
        if isinstance(node, ast.Quantifier):
            return self.quantifier(node, env, scope)
        if isinstance(node, ast.FormulaRef) and node.name in env:
            value = env[node.name]
            if isinstance(value, str) and value in self.agents:
                raise self.error(f"'{node.name}' is a quantified variable bound to an agent, "
                                 "not a formula; compare its quantities (e.g. "
                                 f"'{node.name}.px > 0') or test a region", node.span)
            raise self.error(
                f"'{node.name}' is a quantified variable (a region or a list), not a formula; "
                f"test it with inside({node.name}) or outside({node.name})",
                node.span,
            )
        if isinstance(node, ast.Predicate):
            return self.predicate(node, env)
        if isinstance(node, (ast.Constant, ast.FormulaRef)):
            return node
        changes: dict[str, Any] = {}
        for f in dataclasses.fields(node):  # type: ignore[arg-type]
            value = getattr(node, f.name)
            if isinstance(value, tuple):
                changes[f.name] = tuple(self.formula(v, env, scope) for v in value)
            elif isinstance(value, (*ast.FORMULA_TYPES, *ast.SURFACE_TYPES)):
                changes[f.name] = self.formula(value, env, scope)
        rebuilt: Any = dataclasses.replace(node, **changes)  # type: ignore[type-var]
        return rebuilt

    def predicate(self, node: ast.Predicate, env: Mapping[str, GroupItem]) -> ast.Predicate:
        """Agent references made qualified names (``a.px``, ``dist(a, b)``)."""
        left = self.rewriter.expression(node.left, env)
        right = self.rewriter.expression(node.right, env)
        if left is node.left and right is node.right:
            return node
        return dataclasses.replace(node, left=left, right=right)

    # ------------------------------------------------------------------ regions
    def region_test(self, node: ast.RegionTest, env: Mapping[str, GroupItem], scope: Scope
                    ) -> ast.Predicate:
        fname = "inside" if node.inside else "outside"
        name = node.region
        if name in env:
            value = env[name]
            if not isinstance(value, str):
                raise self.error(
                    f"'{name}' is bound to a list of {len(value)} items, not a region: "
                    f"quantify over it (e.g. 'exists r in {name}: {fname}(r)')",
                    node.name_span,
                )
            if value in self.agents:
                raise self.error(
                    f"'{name}' is bound to agent '{value}', not a region: test a region for "
                    f"it with {fname}(region, {name})", node.name_span)
            name = value
        elif name in self.groups:
            raise self.error(
                f"'{name}' is a group, not a region: quantify over it "
                f"(e.g. 'forall r in {name}: {fname}(r)')",
                node.name_span,
            )
        elif name in self.agents:
            raise self.error(f"'{name}' is an agent, not a region: test a region for it with "
                             f"{fname}(region, {name})", node.name_span)
        if name not in self.regions:
            known = [*self.regions, *(k for k, v in env.items() if isinstance(v, str))]
            listed = ", ".join(self.regions) if self.regions else "none are defined"
            raise self.error(
                f"unknown region '{name}'{did_you_mean(name, known)}; regions: {listed}",
                node.name_span,
            )
        span = node.span
        region = self.regions[name]
        distance = region.signed_distance(span)
        surrogate = (region.affine_surrogate(span) if hasattr(region, "affine_surrogate")
                     else None)
        mapping = self.agent_coordinates(node, name, region, env, scope)
        if mapping:
            distance = rename(distance, mapping)
            surrogate = None if surrogate is None else rename(surrogate, mapping)
        rel = ">=" if node.inside else "<="
        return ast.Predicate(distance, rel, ast.Number(0.0, span), span, surrogate)

    def agent_coordinates(self, node: ast.RegionTest, name: str, region: Region,
                          env: Mapping[str, GroupItem], scope: Scope) -> dict[str, str]:
        """For a region over an agent's own quantities: each of them -> the tested agent's
        qualified name (empty for a region over the mission's own names)."""
        fname = "inside" if node.inside else "outside"
        local = [q for q in region.names if q in self.local_names]
        if node.agent is not None:
            agent = self.rewriter.agent_of(node.agent, node.agent_span, env, f"{fname}()")
            if not local:
                raise self.error(
                    f"region '{name}' lies over {', '.join(region.names)}, not over an "
                    f"agent's own quantities: write {fname}({name}) without an agent",
                    node.agent_span)
        elif not local:
            return {}
        elif len(scope) == 1:
            agent = self.agents[scope[0]]
        else:
            hint = (f"name it: {fname}({name}, r) for the agent r" if not scope else
                    "name one: " + " or ".join(f"{fname}({name}, {v})"
                                               for v in self.scope_variables(env, scope)))
            whose = ("no quantifier binds an agent here" if not scope else
                     f"the innermost quantifier binds {len(scope)} agents")
            raise self.error(
                f"region '{name}' lies over an agent's own {', '.join(local)}, and {whose}; "
                f"{hint}, or quantify over agents (forall a in group: {fname}({name}))",
                node.span)
        missing = [q for q in local if q not in agent.local_names]
        if missing:
            raise self.error(
                f"region '{name}' lies over {', '.join(missing)}, which agent '{agent.name}' "
                f"({agent.kind}) does not have; it has: {', '.join(agent.local_names)}",
                node.span)
        return {q: qualified(agent.name, q) for q in local}

    @staticmethod
    def scope_variables(env: Mapping[str, GroupItem], scope: Scope) -> list[str]:
        """The variables that bind the agents in ``scope`` (for messages)."""
        out = [k for k, v in env.items() if isinstance(v, str) and v in scope]
        return out[-len(scope):] if out else list(scope)

    # ------------------------------------------------------------------ quantifiers
    def quantifier(self, node: ast.Quantifier, env: Mapping[str, GroupItem], scope: Scope
                   ) -> ast.Formula:
        if self.counted:
            return self.expand(node, env, scope)
        self.count(node, env, scope, node)
        self.counted = True
        try:
            return self.expand(node, env, scope)
        finally:
            self.counted = False

    def expand(self, node: ast.Quantifier, env: Mapping[str, GroupItem], scope: Scope
               ) -> ast.Formula:
        bindings = self.bindings(node, env, scope)
        if not bindings:  # no choice of distinct items: forall is true, exists false
            return ast.Constant(node.universal, node.span)
        parts = [self.formula(node.body, bound, inner) for bound, inner in bindings]
        if len(parts) == 1:
            return parts[0]
        cls = ast.And if node.universal else ast.Or
        return cls(tuple(parts), node.span)

    def count(self, node: object, env: Mapping[str, GroupItem], scope: Scope,
              top: ast.Quantifier) -> None:
        """Add the nodes that expanding ``node`` under ``env`` makes to ``spent``, with a
        located error as soon as they pass EXPANSION_NODES (so the work is bounded too)."""
        from ..limits import tree_size

        if isinstance(node, ast.Quantifier):
            bindings = self.bindings(node, env, scope)
            self.spend(int(len(bindings) != 1), top)
            for bound, inner in bindings:
                self.count(node.body, bound, inner, top)
        elif isinstance(node, ast.RegionTest):
            item = env.get(node.region, node.region)
            key = f"region:{node.inside}:{item}" if isinstance(item, str) else ""
            if key not in self.sizes:  # built once per region: the predicate's size
                self.sizes[key] = tree_size(self.region_test(node, env, scope))
            self.spend(self.sizes[key], top)
        elif isinstance(node, (ast.Predicate, ast.Constant, ast.FormulaRef)):
            if id(node) not in self.sizes:
                self.sizes[id(node)] = tree_size(node)
            self.spend(self.sizes[id(node)], top)
        else:
            self.spend(1, top)
            for f in dataclasses.fields(node):  # type: ignore[arg-type]
                value = getattr(node, f.name)
                for child in value if isinstance(value, tuple) else (value,):
                    if isinstance(child, (*ast.FORMULA_TYPES, *ast.SURFACE_TYPES)):
                        self.count(child, env, scope, top)

    def spend(self, nodes: int, top: ast.Quantifier) -> None:
        from ..limits import EXPANSION_NODES

        self.spent += nodes
        if self.spent > EXPANSION_NODES:
            raise self.error(
                f"the quantifiers here expand to more than {EXPANSION_NODES:,} nodes (the "
                "limit EXPANSION_NODES): each item of a list makes a copy of the body, so "
                "nested quantifiers multiply; quantify over fewer items or fewer levels",
                top.span,
            )

    def bindings(self, node: ast.Quantifier, env: Mapping[str, GroupItem], scope: Scope
                 ) -> list[tuple[Mapping[str, GroupItem], Scope]]:
        """The environments (and agent scopes) in which the quantifier's body is expanded,
        one per item or choice of items; none where distinct items cannot be chosen."""
        for name in node.binders:
            clash = ("a region" if name in self.regions else "a group" if name in self.groups
                     else "an agent" if name in self.agents
                     else "a variable of an enclosing quantifier" if name in env else None)
            if clash:
                raise self.error(
                    f"the quantified variable '{name}' hides {clash} of that name; "
                    "choose another name",
                    node.binder_span,
                )
        items = self.domain(node.domain, env)
        if not items:
            raise self.error("quantifier over an empty list", node.domain.span or node.span)
        bindings: list[tuple[GroupItem, ...]]
        if node.distinct:
            # every unordered choice of distinct items (pairs for two variables); a list too
            # short to give one makes forall true and exists false
            bindings = list(itertools.combinations(items, len(node.binders)))
            if not bindings:
                return []
        elif len(node.binders) == 1:
            bindings = [(item,) for item in items]
        else:
            bindings = []
            for item in items:
                if isinstance(item, str) or len(item) != len(node.binders):
                    got = ("an agent" if isinstance(item, str) and item in self.agents
                           else "a region" if isinstance(item, str) else f"{len(item)} items")
                    hint = ""
                    if isinstance(item, str):
                        hint = (f"; for every choice of {len(node.binders)} distinct items "
                                f"write {'forall' if node.universal else 'exists'} "
                                f"{', '.join(node.binders)} in ... (no parentheses)")
                    raise self.error(
                        f"cannot unpack {got} into the {len(node.binders)} variables "
                        f"({', '.join(node.binders)}){hint}",
                        node.binder_span,
                    )
                bindings.append(item)
        out: list[tuple[Mapping[str, GroupItem], Scope]] = []
        for values in bindings:
            bound = dict(env)
            bound.update(zip(node.binders, values))
            agents = tuple(v for v in values if isinstance(v, str) and v in self.agents)
            out.append((bound, agents or scope))
        return out

    def domain(self, node: ast.Domain, env: Mapping[str, GroupItem]) -> tuple[GroupItem, ...]:
        """The items of a list."""
        if isinstance(node, ast.DomainName):
            value = self.element(node, env)
            if isinstance(value, str):
                what = "an agent" if value in self.agents else "a region"
                raise self.error(
                    f"'{node.name}' is {what}, not a list; write [{node.name}] for a list of "
                    f"one {what.split()[-1]}",
                    node.span,
                )
            return value
        if isinstance(node, ast.DomainList):
            return tuple(self.element(item, env) for item in node.items)
        lists = [self.domain(d, env) for d in node.lists]
        lengths = {len(x) for x in lists}
        if len(lengths) > 1:
            shown = ", ".join(str(len(x)) for x in lists)
            raise self.error(f"zip() needs lists of equal length, got lengths {shown}",
                             node.span)
        return tuple(zip(*lists))

    def element(self, node: ast.Domain, env: Mapping[str, GroupItem]) -> GroupItem:
        """One item of a list: a region or agent name, or a list."""
        if not isinstance(node, ast.DomainName):
            return self.domain(node, env)
        name = node.name
        if name in env:
            return env[name]
        if name in self.groups:
            return self.groups[name]
        if name in self.regions or name in self.agents:
            return name
        known = [*self.groups, *self.regions, *self.agents, *env]
        listed = ", ".join(self.groups) if self.groups else "none are defined"
        raise self.error(
            f"unknown group '{name}'{did_you_mean(name, known)}; groups: {listed}", node.span
        )


def _flatten(node: ast.Formula) -> ast.Formula:
    """Nested conjunctions (disjunctions) merged into one, as the parser builds them."""
    if isinstance(node, (ast.Predicate, ast.Constant, ast.FormulaRef)):
        return node
    changes: dict[str, Any] = {}
    for f in dataclasses.fields(node):
        value = getattr(node, f.name)
        if isinstance(value, tuple):
            kids = [_flatten(v) for v in value]
            merged: list[ast.Formula] = []
            for kid in kids:
                same = isinstance(node, (ast.And, ast.Or)) and type(kid) is type(node)
                merged.extend(kid.operands if same else [kid])  # type: ignore[union-attr]
            changes[f.name] = tuple(merged)
        elif isinstance(value, ast.FORMULA_TYPES):
            changes[f.name] = _flatten(value)
    return dataclasses.replace(node, **changes)
