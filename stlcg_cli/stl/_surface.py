"""The parse-tree rules of regions and quantifiers: ``inside(r)``, ``forall x in D: body``.

They build the surface nodes of :mod:`.ast` (``RegionTest``, ``Quantifier`` and its
domains), which :mod:`.desugar` then expands into plain formulas.
"""

from __future__ import annotations

from collections.abc import Sequence

from lark import Token

from ..errors import did_you_mean
from . import ast
from ._spans import ErrorFn, token_span

#: Built-in formulas over regions: inside(region), outside(region).
REGION_TESTS = ("inside", "outside")


def region_test(
    fname: str, span: ast.Span | None, args: Sequence[object], error: ErrorFn
) -> ast.RegionTest:
    """``inside(name)`` / ``outside(name)``: exactly one argument, a region's (or variable's)
    name."""
    if len(args) != 1 or not isinstance(args[0], ast.FormulaRef):
        where = getattr(args[0], "span", None) if len(args) == 1 else None
        raise error(
            f"{fname}() takes one region, by name (e.g. {fname}(goal)); got "
            + (f"{len(args)} arguments" if len(args) != 1 else "an expression"),
            where if where is not None else span,
        )
    return ast.RegionTest(fname == "inside", args[0].name, span, args[0].span)


def binder(
    names: Sequence[Token], span: ast.Span | None, error: ErrorFn
) -> tuple[tuple[str, ...], ast.Span | None]:
    """A quantifier's variables (each bound once) and the span that binds them."""
    seen: set[str] = set()
    for tok in names:
        if str(tok) in seen:
            raise error(f"the variable '{tok}' is bound twice", token_span(tok))
        seen.add(str(tok))
    return tuple(str(t) for t in names), span


def domain_call(
    tok: Token, lists: Sequence[ast.Domain], span: ast.Span | None, error: ErrorFn
) -> ast.DomainZip:
    """``zip(l1, l2, ...)``, the one list function."""
    if str(tok) != "zip":
        raise error(
            f"unknown list function '{tok}'{did_you_mean(str(tok), ['zip'])}; a list is a "
            "group's name, a variable, [a, b, ...] or zip(list, list, ...)",
            token_span(tok),
        )
    if len(lists) < 2:
        raise error("zip() pairs up two or more lists", span)
    return ast.DomainZip(tuple(lists), span)
