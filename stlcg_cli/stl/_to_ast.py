"""Parse tree to AST: one method per grammar rule, checking each operand's kind.

Formulas and arithmetic share one precedence ladder in the grammar, so the tree does not
say whether a parenthesis holds a formula or an expression; the methods here check that
every operand has the kind its operator needs, and say where it does not. Chains of ``and``
(``or``) are collected flat as they are built.
"""

from __future__ import annotations

import math
from collections import deque
from typing import NoReturn, cast

from lark import Token, Transformer_NonRecursive, Tree
from lark.tree import Meta

from ..errors import SpecError, did_you_mean
from . import ast
from ._spans import located, span_of, token_span
from ._surface import (
    AGENT_FUNCTIONS,
    REGION_TESTS,
    Binder,
    agent_call,
    binder,
    domain_call,
    domain_name,
    region_test,
)
from ._units import check_unit, to_seconds

#: Formula nodes as the transformer builds them: the AST's, plus regions and quantifiers.
FORMULA_LIKE = (*ast.FORMULA_TYPES, *ast.SURFACE_TYPES)

#: A node in a formula's place before desugaring: a formula, or a region test or quantifier.
FormulaLike = ast.Formula | ast.RegionTest | ast.Quantifier

_Junction = type[ast.And] | type[ast.Or]


class Chain:
    """A conjunction (disjunction) still being built: operands in a deque, so that a chain
    of n operators costs O(n), not the O(n^2) of a new tuple per operator."""

    __slots__ = ("cls", "operands", "span")

    def __init__(self, cls: _Junction, operands: deque[ast.Formula], span: ast.Span | None
                 ) -> None:
        self.cls = cls
        self.operands = operands
        self.span = span

    def seal(self) -> ast.And | ast.Or:
        """The finished And (Or)."""
        return self.cls(tuple(self.operands), self.span)


#: What a rule's method returns for an operand: an expression, a formula-like node, or a
#: chain still being built.
Built = ast.Expr | FormulaLike | Chain


def _operands(node: ast.Formula | Chain, cls: _Junction) -> deque[ast.Formula]:
    """The operands ``node`` contributes to a ``cls`` chain (its own, if it is one)."""
    if isinstance(node, Chain):
        return node.operands
    return deque(node.operands) if isinstance(node, cls) else deque([node])


def sealed(node: Built) -> ast.Expr | FormulaLike:
    """A finished node: a chain becomes its And or Or."""
    return node.seal() if isinstance(node, Chain) else node


def _with_default(interval: ast.Interval | None) -> ast.Interval:
    """A temporal operator's interval; [0, inf] when none is written."""
    return interval if interval is not None else ast.Interval(0.0, math.inf, None)


def _fmt(x: float) -> str:
    return "inf" if math.isinf(x) else f"{x:g}"


class ToAst(Transformer_NonRecursive[Token, Built]):
    """Builds AST nodes bottom-up, checking operand kinds (formula vs expression).

    Each rule's method is called as ``method(meta, *children)``; the children's types are
    what the grammar's rule holds (tokens, or what the child rules' methods return).
    """

    def __init__(self, text: str, source: str | None) -> None:
        super().__init__()
        self.text = text
        self.source = source

    def _call_userfunc(self, tree: Tree[Token], new_children: list[object] | None = None
                       ) -> object:
        # what lark's v_args(meta=True, inline=True) does, without a wrapper made per call
        children = tree.children if new_children is None else new_children
        method = getattr(self, str(tree.data), None)
        if method is None:
            # lark's Transformer.__default__ is unannotated
            return self.__default__(tree.data, children, tree.meta)  # type: ignore[no-untyped-call]
        return method(tree.meta, *children)

    # -- helpers
    def _err(self, message: str, span: ast.Span | None) -> SpecError:
        return located(message, span, self.text, self.source)

    def _formula(self, node: Built, op: str) -> ast.Formula:
        node = sealed(node)
        if isinstance(node, ast.Name):
            return ast.FormulaRef(node.name, node.span)
        if not isinstance(node, FORMULA_LIKE):
            raise self._err(
                f"the operand of {op} must be a formula, not an arithmetic expression "
                "(compare it, e.g. 'x > 0')",
                node.span,
            )
        # Region tests and quantifiers stand where formulas stand until desugar expands
        # them (before a formula leaves the parser); the AST's types name formulas only.
        return cast(ast.Formula, node)

    def _expr(self, node: Built, op: str) -> ast.Expr:
        node = sealed(node)
        if isinstance(node, ast.FormulaRef):
            return ast.Name(node.name, node.span)
        if not isinstance(node, ast.EXPRESSION_TYPES):
            if isinstance(node, ast.RegionTest):
                raise self._err(
                    f"the operand of {op} must be an arithmetic expression, not a formula: "
                    f"{'inside' if node.inside else 'outside'}() is a formula whose "
                    "robustness is the signed distance to the region",
                    node.span,
                )
            raise self._err(f"the operand of {op} must be an arithmetic expression, not a formula",
                            node.span)
        return node

    # -- atoms
    def number(self, meta: Meta, tok: Token) -> ast.Number:
        value = float(tok)
        if math.isinf(value):
            raise self._err(f"the number {tok} is too large to represent", token_span(tok))
        return ast.Number(value, token_span(tok))

    def bound(self, meta: Meta, tok: Token, unit: Token | None) -> ast.Number:
        value = self.number(meta, tok).value
        if unit is not None:
            check_unit(str(unit), token_span(unit), self._err)
            value = to_seconds(value, str(unit))
            if math.isinf(value):
                raise self._err(f"the time {tok}{unit} is too large to represent",
                                span_of(meta))
        return ast.Number(value, span_of(meta))

    def negative_bound(self, meta: Meta, tok: Token, unit: Token | None) -> NoReturn:
        shown = f"-{tok}{unit if unit is not None else ''}"
        raise self._err(f"interval bounds are times from now and must be >= 0, got {shown}",
                        span_of(meta))

    def infinity(self, meta: Meta) -> ast.Number:
        return ast.Number(math.inf, span_of(meta))

    def name(self, meta: Meta, tok: Token) -> ast.FormulaRef:
        # A bare name is a signal in arithmetic and a named formula elsewhere; operators decide.
        return ast.FormulaRef(str(tok), token_span(tok))

    def true(self, meta: Meta) -> ast.Constant:
        return ast.Constant(True, span_of(meta))

    def false(self, meta: Meta) -> ast.Constant:
        return ast.Constant(False, span_of(meta))

    def group(self, meta: Meta, inner: Built) -> Built:
        return inner

    def arguments(self, meta: Meta, *args: Built) -> list[Built]:
        return list(args)

    def call(self, meta: Meta, tok: Token, args: list[Built] | None
             ) -> ast.Call | ast.RegionTest:
        fname = str(tok)
        span = span_of(meta)
        if fname in REGION_TESTS:
            return region_test(fname, span, args or [], self._err)
        if fname in AGENT_FUNCTIONS:
            return agent_call(fname, span, [sealed(a) for a in args or []], self._err)
        if fname not in ast.FUNCTIONS:
            raise self._err(
                f"unknown function '{fname}'"
                f"{did_you_mean(fname, [*ast.FUNCTIONS, *REGION_TESTS, *AGENT_FUNCTIONS])}; "
                f"known: {', '.join(sorted(ast.FUNCTIONS))}, dist(agent, agent) (and the "
                f"formulas {', '.join(REGION_TESTS)})",
                token_span(tok),
            )
        exprs = [self._expr(a, f"{fname}()") for a in (args or [])]
        arity = ast.FUNCTIONS[fname]
        if arity is not None and len(exprs) != arity:
            raise self._err(f"{fname}() takes {arity} argument, got {len(exprs)}", span)
        if arity is None and not exprs:
            raise self._err(f"{fname}() needs at least one argument", span)
        return ast.Call(fname, tuple(exprs), span)

    # -- quantifiers (see _surface)
    def _quantifier(
        self, universal: bool, meta: Meta, names: Binder, domain: ast.Domain, body: Built
    ) -> ast.Quantifier:
        binders, binder_span, distinct = names
        return ast.Quantifier(
            universal, binders, domain, self._formula(body, "a quantifier"), span_of(meta),
            binder_span, distinct,
        )

    def forall(self, meta: Meta, names: Binder, domain: ast.Domain, body: Built
               ) -> ast.Quantifier:
        return self._quantifier(True, meta, names, domain, body)

    def exists(self, meta: Meta, names: Binder, domain: ast.Domain, body: Built
               ) -> ast.Quantifier:
        return self._quantifier(False, meta, names, domain, body)

    def binder(self, meta: Meta, *names: Token) -> Binder:
        return binder(names, span_of(meta), self._err)

    def distinct_binder(self, meta: Meta, *names: Token) -> Binder:
        return binder(names, span_of(meta), self._err, distinct=True)

    def domain_name(self, meta: Meta, tok: Token) -> ast.DomainName:
        return domain_name(tok, self._err)

    def domain_list(self, meta: Meta, *items: ast.Domain | None) -> ast.DomainList:
        return ast.DomainList(tuple(i for i in items if i is not None), span_of(meta))

    def domain_call(self, meta: Meta, tok: Token, *lists: ast.Domain) -> ast.DomainZip:
        return domain_call(tok, lists, span_of(meta), self._err)

    # -- arithmetic
    def _binary(self, op: str, meta: Meta, left: Built, right: Built) -> ast.BinaryOp:
        return ast.BinaryOp(op, self._expr(left, f"'{op}'"), self._expr(right, f"'{op}'"),
                            span_of(meta))

    def add(self, meta: Meta, a: Built, b: Built) -> ast.BinaryOp:
        return self._binary("+", meta, a, b)

    def sub(self, meta: Meta, a: Built, b: Built) -> ast.BinaryOp:
        return self._binary("-", meta, a, b)

    def mul(self, meta: Meta, a: Built, b: Built) -> ast.BinaryOp:
        return self._binary("*", meta, a, b)

    def div(self, meta: Meta, a: Built, b: Built) -> ast.BinaryOp:
        return self._binary("/", meta, a, b)

    def pow(self, meta: Meta, a: Built, b: Built) -> ast.BinaryOp:
        return self._binary("^", meta, a, b)

    def neg(self, meta: Meta, a: Built) -> ast.Number | ast.Negate:
        operand = self._expr(a, "unary '-'")
        if isinstance(operand, ast.Number):
            return ast.Number(-operand.value, span_of(meta))
        return ast.Negate(operand, span_of(meta))

    def predicate(self, meta: Meta, left: Built, rel: Token, right: Built) -> ast.Predicate:
        return ast.Predicate(
            self._expr(left, f"'{rel}'"), str(rel), self._expr(right, f"'{rel}'"), span_of(meta)
        )

    # -- boolean
    def not_(self, meta: Meta, a: Built) -> ast.Not:
        return ast.Not(self._formula(a, "'not'"), span_of(meta))

    def _nary(self, cls: _Junction, op: str, meta: Meta, a: Built, b: Built) -> Chain:
        # Chains of the same operator merge (grouped ones too: (a and b) and c has three
        # operands); the larger chain absorbs the smaller, so any nesting costs O(n log n).
        left = _operands(a if isinstance(a, Chain) and a.cls is cls else self._formula(a, op),
                         cls)
        right = _operands(b if isinstance(b, Chain) and b.cls is cls else self._formula(b, op),
                          cls)
        if len(left) >= len(right):
            left.extend(right)
            merged = left
        else:
            right.extendleft(reversed(left))
            merged = right
        return Chain(cls, merged, span_of(meta))

    def and_(self, meta: Meta, a: Built, b: Built) -> Chain:
        return self._nary(ast.And, "'and'", meta, a, b)

    def or_(self, meta: Meta, a: Built, b: Built) -> Chain:
        return self._nary(ast.Or, "'or'", meta, a, b)

    def implies(self, meta: Meta, a: Built, b: Built) -> ast.Implies:
        return ast.Implies(self._formula(a, "'implies'"), self._formula(b, "'implies'"),
                           span_of(meta))

    def iff(self, meta: Meta, a: Built, b: Built) -> ast.Iff:
        return ast.Iff(self._formula(a, "'iff'"), self._formula(b, "'iff'"), span_of(meta))

    # -- temporal
    def interval(self, meta: Meta, lo: ast.Number, hi: ast.Number) -> ast.Interval:
        span = span_of(meta)
        lo_v, hi_v = lo.value, hi.value
        if math.isinf(lo_v):
            raise self._err("the lower bound of an interval must be finite", lo.span)
        if hi_v < lo_v:
            raise self._err(
                f"empty interval [{_fmt(lo_v)}, {_fmt(hi_v)}]: the upper bound is below the lower",
                span,
            )
        return ast.Interval(lo_v, hi_v, span)

    def eventually(self, meta: Meta, interval: ast.Interval | None, a: Built) -> ast.Eventually:
        return ast.Eventually(_with_default(interval), self._formula(a, "'eventually'"),
                              span_of(meta))

    def always(self, meta: Meta, interval: ast.Interval | None, a: Built) -> ast.Always:
        return ast.Always(_with_default(interval), self._formula(a, "'always'"), span_of(meta))

    def once(self, meta: Meta, interval: ast.Interval | None, a: Built) -> ast.Once:
        return ast.Once(_with_default(interval), self._formula(a, "'once'"), span_of(meta))

    def historically(self, meta: Meta, interval: ast.Interval | None, a: Built
                     ) -> ast.Historically:
        return ast.Historically(_with_default(interval), self._formula(a, "'historically'"),
                                span_of(meta))

    def until(self, meta: Meta, a: Built, interval: ast.Interval | None, b: Built) -> ast.Until:
        return ast.Until(_with_default(interval), self._formula(a, "'until'"),
                         self._formula(b, "'until'"), span_of(meta))

    def strict_until(self, meta: Meta, a: Built, interval: ast.Interval | None, b: Built
                     ) -> ast.Formula:
        """stlpy's until, ``a Us[lo, hi] b``: b at some t' in t + [lo, hi] and a at every
        sample of t + [lo, t'), not at t' itself. Sugar for ``F[lo, lo] ((a or b) U[0, hi -
        lo] b)``: with a or b in place of a, the non-strict until's demand at t' is met by b
        there, and before the first sample where b holds, a or b is a (see docs)."""
        span = span_of(meta)
        window = _with_default(interval)
        phi = self._formula(a, "'strict_until'")
        psi = self._formula(b, "'strict_until'")
        rest = ast.Interval(0.0, window.hi - window.lo, window.span)
        chain = ast.Until(rest, ast.Or((phi, psi), span), psi, span)
        if window.lo == 0:
            return chain
        return ast.Eventually(ast.Interval(window.lo, window.lo, window.span), chain, span)

    def release(self, meta: Meta, a: Built, interval: ast.Interval | None, b: Built
                ) -> ast.Release:
        return ast.Release(_with_default(interval), self._formula(a, "'release'"),
                           self._formula(b, "'release'"), span_of(meta))

    def since(self, meta: Meta, a: Built, interval: ast.Interval | None, b: Built) -> ast.Since:
        return ast.Since(_with_default(interval), self._formula(a, "'since'"),
                         self._formula(b, "'since'"), span_of(meta))
