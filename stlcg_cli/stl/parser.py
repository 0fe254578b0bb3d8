"""Parse STL text into the AST of :mod:`stlcg_cli.stl.ast`, with located errors.

The public entry points. The work is split by stage: ``_grammar`` (the Lark parser and
syntax errors), ``_to_ast`` (parse tree to AST, checking operand kinds), ``_surface``
(region tests and quantifiers), ``_units`` (time units of interval bounds), then
:mod:`.desugar` expands regions and quantifiers; named-formula references are resolved here.
"""

from __future__ import annotations

import contextlib
import dataclasses
import gc
from collections.abc import Iterator, Mapping
from typing import TYPE_CHECKING, Any

from lark import Token, Tree
from lark.exceptions import VisitError

from ..errors import SpecError, did_you_mean
from ..limits import check_nesting
from . import ast
from ._grammar import parse_tree
from ._spans import located
from ._surface import REGION_TESTS as REGION_TESTS
from ._to_ast import FORMULA_LIKE, ToAst, sealed
from ._units import TIME_UNITS as TIME_UNITS

if TYPE_CHECKING:
    from .agents import Agents
    from .regions import GroupItem, Region

__all__ = [
    "REGION_TESTS",
    "TIME_UNITS",
    "formula_references",
    "parse_expression",
    "parse_formula",
    "parse_formula_with",
    "resolve_references",
]


def parse_formula(
    text: str,
    formulas: Mapping[str, ast.Formula] | None = None,
    *,
    source: str | None = None,
    resolve: bool = True,
    regions: Mapping[str, object] | None = None,
    groups: Mapping[str, object] | None = None,
    agents: Agents | None = None,
) -> ast.Formula:
    """Parse STL text into a formula.

    ``formulas`` maps names to already-parsed formulas that the text may refer to by name
    (``reach and speed_limit``); references to them are replaced by the formulas themselves.
    With ``resolve=False`` references stay as ``ast.FormulaRef`` nodes (for callers that
    order named formulas by their dependencies first). ``regions`` maps names to region
    objects (a loaded ``Mission``'s ``regions``) or their mission-file form, e.g.
    ``{"ball": {"center": {"px": 0, "py": 0}, "radius": 1}}``, for ``inside(...)`` and
    ``outside(...)``; ``groups`` maps names to lists of region names, group names and lists for
    ``forall`` / ``exists``. ``agents`` maps a fleet mission's agent names to what the
    language knows of each (:class:`~stlcg_cli.stl.agents.AgentInfo`, or a loaded
    ``Mission``'s ``agents``): ``r1.px``, ``a.px`` for a variable bound to an agent,
    ``dist(a, b)`` and regions tested per agent. All are expanded away here: the result holds
    only plain predicates over qualified names and Boolean and temporal operators. Raises
    ``SpecError`` with line, column and a caret for any problem.
    """
    from .desugar import make_regions, resolve_groups

    table = make_regions(regions)
    return parse_formula_with(
        text, table, resolve_groups(groups, table, agents=tuple(agents or ())), formulas,
        source=source, resolve=resolve, agents=agents,
    )


def parse_formula_with(
    text: str,
    regions: Mapping[str, Region],
    groups: Mapping[str, tuple[GroupItem, ...]],
    formulas: Mapping[str, ast.Formula] | None = None,
    *,
    source: str | None = None,
    resolve: bool = True,
    agents: Agents | None = None,
) -> ast.Formula:
    """:func:`parse_formula` over validated tables (see ``desugar.make_regions`` and
    ``desugar.resolve_groups``)."""
    from .desugar import desugar

    with _collector_paused():
        node = _build(parse_tree(text, source), text, source)
    if not isinstance(node, FORMULA_LIKE):
        raise located(
            "expected a formula (e.g. 'x > 0'), found an arithmetic expression",
            node.span,
            text,
            source,
        )
    formula = desugar(node, regions, groups,
                      lambda message, span: located(message, span, text, source), agents)
    if not resolve:
        return formula
    return resolve_references(formula, formulas or {}, text=text, source=source)


def parse_expression(text: str, *, source: str | None = None) -> ast.Expr:
    """Parse an arithmetic expression (a mission's signal definition such as ``norm(px, py)``)."""
    with _collector_paused():
        node = _build(parse_tree(text, source), text, source)
    if isinstance(node, ast.FormulaRef):
        return ast.Name(node.name, node.span)
    if not isinstance(node, ast.EXPRESSION_TYPES):
        raise located(
            "expected an arithmetic expression, found a formula", node.span, text, source
        )
    return node


@contextlib.contextmanager
def _collector_paused() -> Iterator[None]:
    """Pause the cyclic garbage collector while a parse allocates its (acyclic) trees.

    Parse trees and ASTs hold no reference cycles, but a 100,000-operator formula allocates
    millions of objects, and each full collection rescans all of them: with the collector
    running, parse time grows faster than the text.
    """
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


def _build(
    tree: Tree[Token], text: str, source: str | None
) -> ast.Expr | ast.Formula | ast.RegionTest | ast.Quantifier:
    """The AST of a parse tree, built without recursion (a 100,000-operator chain is fine),
    then checked against :data:`~stlcg_cli.limits.NESTING_DEPTH`."""
    try:
        node = sealed(ToAst(text, source).transform(tree))
    except VisitError as err:
        if isinstance(err.orig_exc, SpecError):
            raise err.orig_exc from None
        raise

    def error(message: str, span: object) -> SpecError:
        return located(message, span if isinstance(span, ast.Span) else None, text, source)

    check_nesting(node, error)
    return node


def resolve_references(
    node: ast.Formula,
    formulas: Mapping[str, ast.Formula],
    *,
    text: str | None = None,
    source: str | None = None,
) -> ast.Formula:
    """Replace each ``ast.FormulaRef`` by the named formula; unknown names are errors."""
    if isinstance(node, ast.FormulaRef):
        if node.name in formulas:
            return formulas[node.name]
        hint = did_you_mean(node.name, list(formulas))
        if formulas:
            msg = (f"unknown formula '{node.name}'{hint}; a signal must be compared to "
                   f"become a formula (e.g. '{node.name} > 0')")
        else:
            msg = (f"'{node.name}' is not a formula: compare it to become one "
                   f"(e.g. '{node.name} > 0')")
        raise located(msg, node.span, text or "", source)
    if isinstance(node, (ast.Predicate, ast.Constant)):
        return node
    changes: dict[str, Any] = {}  # per field, each of its own type
    for f in dataclasses.fields(node):
        value = getattr(node, f.name)
        if isinstance(value, tuple):
            changes[f.name] = tuple(
                resolve_references(v, formulas, text=text, source=source) for v in value
            )
        elif isinstance(value, ast.FORMULA_TYPES):
            changes[f.name] = resolve_references(value, formulas, text=text, source=source)
    return dataclasses.replace(node, **changes)


def formula_references(node: ast.Formula) -> list[ast.FormulaRef]:
    """Every named-formula reference in a formula, in source order."""
    if isinstance(node, ast.FormulaRef):
        return [node]
    out: list[ast.FormulaRef] = []
    for child in ast.children(node):
        out.extend(formula_references(child))
    return out
