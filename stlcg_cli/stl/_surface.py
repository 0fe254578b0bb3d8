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
#: Built-in functions over agents (fleet missions): dist(a, b), the distance between two
#: agents' positions. ``desugar`` expands them; they take agents, not expressions.
AGENT_FUNCTIONS = {"dist": 2}


def region_test(
    fname: str, span: ast.Span | None, args: Sequence[object], error: ErrorFn
) -> ast.RegionTest:
    """``inside(name)`` / ``outside(name)``: one argument, a region's (or variable's) name;
    ``inside(name, agent)`` also names the agent whose coordinates are tested."""
    if len(args) not in (1, 2) or not all(isinstance(a, ast.FormulaRef) for a in args):
        bad = [a for a in args if not isinstance(a, ast.FormulaRef)]
        where = getattr(bad[0], "span", None) if bad and len(args) in (1, 2) else None
        raise error(
            f"{fname}() takes one region, by name (e.g. {fname}(goal)), and optionally the "
            f"agent it tests (e.g. {fname}(goal, r1)); got "
            + (f"{len(args)} arguments" if len(args) not in (1, 2) else "an expression"),
            where if where is not None else span,
        )
    region = args[0]
    if not isinstance(region, ast.FormulaRef):  # checked above; for the type checker
        raise error(f"{fname}() takes a region by name", span)
    if "." in region.name:
        raise error(f"'{region.name}' is not a region's name: a region is named without a dot "
                    f"(for an agent's coordinates write {fname}(region, agent))", region.span)
    agent = args[1] if len(args) == 2 else None
    if isinstance(agent, ast.FormulaRef) and "." in agent.name:
        raise error(f"the second argument of {fname}() is an agent, by name (e.g. r1 or a "
                    f"variable a), not '{agent.name}'", agent.span)
    return ast.RegionTest(
        fname == "inside", region.name, span, region.span,
        agent.name if isinstance(agent, ast.FormulaRef) else None,
        agent.span if isinstance(agent, ast.FormulaRef) else None,
    )


def agent_call(
    fname: str, span: ast.Span | None, args: Sequence[object], error: ErrorFn
) -> ast.Call:
    """``dist(a, b)``: two agents (or variables bound to agents) by name."""
    arity = AGENT_FUNCTIONS[fname]
    names: list[ast.Expr] = []
    for arg in args:
        if not isinstance(arg, ast.FormulaRef) or "." in arg.name:
            raise error(f"{fname}() takes {arity} agents by name (e.g. {fname}(r1, r2), or "
                        f"variables bound to agents)", getattr(arg, "span", None) or span)
        names.append(ast.Name(arg.name, arg.span))
    if len(names) != arity:
        raise error(f"{fname}() takes {arity} agents, got {len(names)}", span)
    return ast.Call(fname, tuple(names), span)


#: A quantifier's variables, the span that binds them, and whether they range over choices of
#: distinct items (``x, y in L``) rather than unpack each item (``(x, y) in L``).
Binder = tuple[tuple[str, ...], "ast.Span | None", bool]


def binder(
    names: Sequence[Token], span: ast.Span | None, error: ErrorFn, *, distinct: bool = False
) -> Binder:
    """A quantifier's variables (each bound once, names without a dot)."""
    seen: set[str] = set()
    for tok in names:
        if "." in str(tok):
            raise error(f"a quantified variable is a plain name, not '{tok}'", token_span(tok))
        if str(tok) in seen:
            raise error(f"the variable '{tok}' is bound twice", token_span(tok))
        seen.add(str(tok))
    return tuple(str(t) for t in names), span, distinct


def domain_name(tok: Token, error: ErrorFn) -> ast.DomainName:
    """A list by name (a group or a variable): a plain name."""
    if "." in str(tok):
        raise error(f"a list is a group's or a variable's name, not '{tok}'", token_span(tok))
    return ast.DomainName(str(tok), token_span(tok))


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
