"""Parse STL text into the AST of :mod:`stlcg_cli.stl.ast`, with located errors."""

from __future__ import annotations

import contextlib
import gc
import hashlib
import math
import os
import re
from collections import deque
from collections.abc import Iterator, Mapping
from functools import lru_cache
from importlib import resources
from pathlib import Path

from lark import Lark, Token, Transformer_NonRecursive, Tree
from lark import __version__ as lark_version
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, VisitError

from ..errors import SpecError, did_you_mean
from ..limits import check_nesting
from . import ast

_TOKEN_NAMES = {
    "LPAR": "'('",
    "RPAR": "')'",
    "LSQB": "'['",
    "RSQB": "']'",
    "COMMA": "','",
    "NUMBER": "a number",
    "NAME": "a name",
    "REL": "a comparison (< <= > >= ==)",
    "PLUS": "'+'",
    "MINUS": "'-'",
    "STAR": "'*'",
    "SLASH": "'/'",
    "CIRCUMFLEX": "'^'",
    "COLON": "':'",
    "$END": "end of input",
}


def _grammar_text() -> str:
    """The grammar: package data in an installed wheel, ``grammars/`` in a source checkout."""
    packaged = resources.files("stlcg_cli").joinpath("grammars/stl.lark")
    if packaged.is_file():
        return packaged.read_text(encoding="utf-8")
    source_tree = Path(__file__).resolve().parents[2] / "grammars" / "stl.lark"
    return source_tree.read_text(encoding="utf-8")


def _grammar_cache(grammar: str) -> str | bool:
    """Where Lark keeps the analysed grammar between processes (False: do not cache).

    A file in the user's own cache folder ($XDG_CACHE_HOME or ~/.cache, then stlplan/),
    never a shared temporary folder; Lark checks a SHA-256 of the grammar and options stored
    in it and rebuilds on any mismatch or read error. STLPLAN_NO_CACHE=1 turns it off.
    """
    if os.environ.get("STLPLAN_NO_CACHE", "") not in ("", "0"):
        return False
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    folder = Path(base) / "stlplan" / "grammar"
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    digest = hashlib.sha256(grammar.encode("utf-8")).hexdigest()[:16]
    return str(folder / f"stl-{digest}-lark-{lark_version}.pickle")


@lru_cache(maxsize=1)
def _parser() -> Lark:
    grammar = _grammar_text()
    return Lark(
        grammar,
        parser="lalr",
        lexer="basic",  # keywords are reserved everywhere, not only where they may appear
        propagate_positions=True,
        maybe_placeholders=True,
        cache=_grammar_cache(grammar),
    )


def parse_formula(
    text: str,
    formulas: Mapping[str, ast.Formula] | None = None,
    *,
    source: str | None = None,
    resolve: bool = True,
    regions: Mapping[str, object] | None = None,
    groups: Mapping[str, object] | None = None,
) -> ast.Formula:
    """Parse STL text into a formula.

    ``formulas`` maps names to already-parsed formulas that the text may refer to by name
    (``reach and speed_limit``); references to them are replaced by the formulas themselves.
    With ``resolve=False`` references stay as :class:`ast.FormulaRef` nodes (for callers that
    order named formulas by their dependencies first). ``regions`` maps names to
    :mod:`~stlcg_cli.stl.regions` objects (or their mission-file form, e.g.
    ``{"ball": {"center": {"px": 0, "py": 0}, "radius": 1}}``) for ``inside(...)`` and
    ``outside(...)``; ``groups`` maps names to lists of region names, group names and lists for
    ``forall`` / ``exists``. Both are expanded away here: the result holds only plain
    predicates and Boolean and temporal operators. Raises :class:`SpecError` with line, column
    and a caret for any problem.
    """
    from .desugar import make_regions, resolve_groups

    table = make_regions(regions)
    return parse_formula_with(
        text, table, resolve_groups(groups, table), formulas, source=source, resolve=resolve
    )


def parse_formula_with(
    text: str,
    regions: Mapping[str, object],
    groups: Mapping[str, tuple],
    formulas: Mapping[str, ast.Formula] | None = None,
    *,
    source: str | None = None,
    resolve: bool = True,
) -> ast.Formula:
    """:func:`parse_formula` over validated tables (see ``desugar.make_regions`` and
    ``desugar.resolve_groups``)."""
    from .desugar import desugar

    with _collector_paused():
        node = _build(_parse_tree(text, source), text, source)
    if not isinstance(node, _FORMULA_LIKE):
        raise _located(
            "expected a formula (e.g. 'x > 0'), found an arithmetic expression",
            node.span,
            text,
            source,
        )
    node = desugar(node, regions, groups,  # type: ignore[arg-type]
                   lambda message, span: _located(message, span, text, source))
    if not resolve:
        return node
    return resolve_references(node, formulas or {}, text=text, source=source)


def parse_expression(text: str, *, source: str | None = None) -> ast.Expr:
    """Parse an arithmetic expression (a mission's signal definition such as ``norm(px, py)``)."""
    with _collector_paused():
        node = _build(_parse_tree(text, source), text, source)
    if isinstance(node, ast.FormulaRef):
        return ast.Name(node.name, node.span)
    if not isinstance(node, ast.EXPRESSION_TYPES):
        raise _located(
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


def _parse_tree(text: str, source: str | None) -> Tree:
    if not text.strip() or all(
        not line.strip() or line.strip().startswith("#") for line in text.splitlines()
    ):
        raise SpecError("empty specification", text=text, line=1, column=1, source=source)
    try:
        return _parser().parse(text)
    except UnexpectedInput as err:
        raise _syntax_error(err, text, source) from None


def _build(tree: Tree, text: str, source: str | None):
    """The AST of a parse tree, built without recursion (a 100,000-operator chain is fine),
    then checked against :data:`~stlcg_cli.limits.NESTING_DEPTH`."""
    try:
        node = _sealed(_ToAst(text, source).transform(tree))
    except VisitError as err:
        if isinstance(err.orig_exc, SpecError):
            raise err.orig_exc from None
        raise
    check_nesting(node, lambda message, span: _located(message, span, text, source))
    return node


def _syntax_error(err: UnexpectedInput, text: str, source: str | None) -> SpecError:
    line = getattr(err, "line", None)
    column = getattr(err, "column", None)
    if isinstance(err, UnexpectedEOF) or line in (None, -1):
        lines = text.splitlines() or [""]
        line, column = len(lines), len(lines[-1]) + 1
        message = "unexpected end of input"
    elif isinstance(err, UnexpectedCharacters):
        message = f"unexpected character {text[err.pos_in_stream]!r}"
    else:
        token = err.token  # type: ignore[attr-defined]
        shown = "end of input" if token.type == "$END" else repr(str(token))
        message = f"unexpected {shown}"
        if token.type == "$END":
            lines = text.splitlines() or [""]
            line, column = len(lines), len(lines[-1]) + 1
    hint = _relation_hint(err, text)
    if hint:
        return SpecError(hint, text=text, line=line, column=column, source=source)
    stray = _stray_unit(err, text)
    if stray is not None:
        name, start = stray
        line = text.count("\n", 0, start) + 1
        column = start - (text.rfind("\n", 0, start) + 1) + 1
        return SpecError(f"unexpected {name!r}; expected ',', ']' or a time unit (ms, s, min, h)",
                         text=text, line=line, column=column, source=source)
    expected = sorted(
        {_TOKEN_NAMES.get(e, _keyword_name(e)) for e in (getattr(err, "expected", None) or [])}
    )
    if expected:
        if len(expected) > 8:
            expected = [*expected[:8], "..."]
        message += "; expected " + ", ".join(expected)
    return SpecError(message, text=text, line=line, column=column, source=source)


_NUMBER_THEN_NAME = re.compile(r"[0-9.]\s*([A-Za-z_][A-Za-z0-9_]*)\s*$")


def _stray_unit(err: UnexpectedInput, text: str) -> tuple[str, int] | None:
    """(name, offset) of a name after an interval bound that was not a unit (``F[1, 2 x > 0``).

    The grammar reads ``NUMBER NAME`` as a bound with a unit, so a missing ']' surfaces one
    token late; the error belongs at the name.
    """
    token = getattr(err, "token", None)
    expected = set(getattr(err, "expected", None) or ())
    if token is None or not expected or not expected <= {"COMMA", "RSQB"}:
        return None
    match = _NUMBER_THEN_NAME.search(text, 0, token.start_pos or 0)
    if match is None or match.group(1) in TIME_UNITS:
        return None
    return match.group(1), match.start(1)


def _relation_hint(err: UnexpectedInput, text: str) -> str | None:
    """A specific message for '!=' and a lone '=', which are not relations of the language."""
    pos = getattr(err, "pos_in_stream", None)
    if pos is None:
        token = getattr(err, "token", None)
        pos = getattr(token, "start_pos", None)
    if pos is None or not 0 <= pos < len(text):
        return None
    if text.startswith("!=", pos):
        return ("'!=' is not a relation of the language: a != b fails only where a equals b "
                "exactly, so its robustness |a - b| gives no margin worth planning for; write "
                "'abs(a - b) >= eps' with the margin eps you need")
    if text[pos] == "=" and isinstance(err, UnexpectedCharacters):
        return ("unexpected '='; relations are <, <=, >, >= and == (equality, rarely robust: "
                "prefer 'abs(a - b) <= eps')")
    return None


def _keyword_name(terminal: str) -> str:
    """A readable name for an anonymous keyword terminal such as ``AND`` or ``__ANON_3``."""
    for literal, term in _literals().items():
        if term == terminal:
            return repr(literal)
    return terminal.lower()


@lru_cache(maxsize=1)
def _literals() -> dict[str, str]:
    out: dict[str, str] = {}
    for term in _parser().terminals:
        pattern = term.pattern
        if pattern.type == "str":
            out[pattern.value] = term.name
    return out


def _located(message: str, span: ast.Span | None, text: str, source: str | None) -> SpecError:
    if span is None:
        return SpecError(message, source=source)
    return SpecError(message, text=text, line=span.line, column=span.column, source=source)


def _span_of(meta) -> ast.Span | None:
    if getattr(meta, "empty", True):
        return None
    return ast.Span(
        meta.line, meta.column, meta.end_line, meta.end_column, meta.start_pos, meta.end_pos
    )


def _token_span(tok: Token) -> ast.Span:
    return ast.Span(
        tok.line,
        tok.column,
        tok.end_line or tok.line,
        tok.end_column or tok.column,
        tok.start_pos or 0,
        tok.end_pos or 0,
    )


#: Formula nodes as the transformer builds them: the AST's, plus regions and quantifiers.
_FORMULA_LIKE = (*ast.FORMULA_TYPES, *ast.SURFACE_TYPES)

#: Built-in formulas over regions: inside(region), outside(region).
REGION_TESTS = ("inside", "outside")


def _kind(node) -> str:
    return "formula" if isinstance(node, _FORMULA_LIKE) else "expression"


class _Chain:
    """A conjunction (disjunction) still being built: operands in a deque, so that a chain
    of n operators costs O(n), not the O(n^2) of a new tuple per operator."""

    __slots__ = ("cls", "operands", "span")

    def __init__(self, cls: type, operands: deque, span: ast.Span | None) -> None:
        self.cls = cls
        self.operands = operands
        self.span = span

    def seal(self) -> ast.Formula:
        return self.cls(tuple(self.operands), self.span)


def _operands(node, cls: type) -> deque:
    """The operands ``node`` contributes to a ``cls`` chain (its own, if it is one)."""
    if isinstance(node, _Chain):
        return node.operands
    return deque(node.operands) if isinstance(node, cls) else deque([node])


def _sealed(node):
    """A finished node: a chain becomes its And or Or."""
    return node.seal() if isinstance(node, _Chain) else node


class _ToAst(Transformer_NonRecursive):
    """Builds AST nodes bottom-up, checking operand kinds (formula vs expression).

    Each rule's method is called as ``method(meta, *children)``.
    """

    def __init__(self, text: str, source: str | None) -> None:
        super().__init__()
        self.text = text
        self.source = source

    def _call_userfunc(self, tree, new_children=None):
        # what lark's v_args(meta=True, inline=True) does, without a wrapper made per call
        children = tree.children if new_children is None else new_children
        method = getattr(self, str(tree.data), None)
        if method is None:
            return self.__default__(tree.data, children, tree.meta)
        return method(tree.meta, *children)

    # -- helpers
    def _err(self, message: str, span: ast.Span | None) -> SpecError:
        return _located(message, span, self.text, self.source)

    def _formula(self, node, op: str):
        node = _sealed(node)
        if isinstance(node, ast.Name):
            return ast.FormulaRef(node.name, node.span)
        if not isinstance(node, _FORMULA_LIKE):
            raise self._err(
                f"the operand of {op} must be a formula, not an arithmetic expression "
                "(compare it, e.g. 'x > 0')",
                node.span,
            )
        return node

    def _expr(self, node, op: str):
        node = _sealed(node)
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

    def _interval(self, interval, span):
        return interval if interval is not None else ast.Interval(0.0, math.inf, None)

    # -- atoms
    def number(self, meta, tok):
        value = float(tok)
        if math.isinf(value):
            raise self._err(f"the number {tok} is too large to represent", _token_span(tok))
        return ast.Number(value, _token_span(tok))

    def bound(self, meta, tok, unit):
        value = self.number(meta, tok).value
        if unit is not None:
            _check_unit(str(unit), _token_span(unit), self._err)
            value = _to_seconds(value, str(unit))
            if math.isinf(value):
                raise self._err(f"the time {tok}{unit} is too large to represent",
                                _span_of(meta))
        return ast.Number(value, _span_of(meta))

    def negative_bound(self, meta, tok, unit):
        shown = f"-{tok}{unit if unit is not None else ''}"
        raise self._err(f"interval bounds are times from now and must be >= 0, got {shown}",
                        _span_of(meta))

    def infinity(self, meta):
        return ast.Number(math.inf, _span_of(meta))

    def name(self, meta, tok):
        # A bare name is a signal in arithmetic and a named formula elsewhere; operators decide.
        return ast.FormulaRef(str(tok), _token_span(tok))

    def true(self, meta):
        return ast.Constant(True, _span_of(meta))

    def false(self, meta):
        return ast.Constant(False, _span_of(meta))

    def group(self, meta, inner):
        return inner

    def arguments(self, meta, *args):
        return list(args)

    def call(self, meta, tok, args):
        fname = str(tok)
        span = _span_of(meta)
        if fname in REGION_TESTS:
            return self._region_test(fname, span, args or [])
        if fname not in ast.FUNCTIONS:
            raise self._err(
                f"unknown function '{fname}'"
                f"{did_you_mean(fname, [*ast.FUNCTIONS, *REGION_TESTS])}; "
                f"known: {', '.join(sorted(ast.FUNCTIONS))} (and the formulas "
                f"{', '.join(REGION_TESTS)})",
                _token_span(tok),
            )
        args = [self._expr(a, f"{fname}()") for a in (args or [])]
        arity = ast.FUNCTIONS[fname]
        if arity is not None and len(args) != arity:
            raise self._err(f"{fname}() takes {arity} argument, got {len(args)}", span)
        if arity is None and not args:
            raise self._err(f"{fname}() needs at least one argument", span)
        return ast.Call(fname, tuple(args), span)

    def _region_test(self, fname: str, span, args) -> ast.RegionTest:
        if len(args) != 1 or not isinstance(args[0], ast.FormulaRef):
            where = args[0].span if len(args) == 1 and args[0].span is not None else span
            raise self._err(
                f"{fname}() takes one region, by name (e.g. {fname}(goal)); got "
                + (f"{len(args)} arguments" if len(args) != 1 else "an expression"),
                where,
            )
        return ast.RegionTest(fname == "inside", args[0].name, span, args[0].span)

    # -- quantifiers
    def _quantifier(self, universal: bool, meta, binder, domain, body):
        names, binder_span = binder
        return ast.Quantifier(
            universal, names, domain, self._formula(body, "a quantifier"), _span_of(meta),
            binder_span,
        )

    def forall(self, meta, binder, domain, body):
        return self._quantifier(True, meta, binder, domain, body)

    def exists(self, meta, binder, domain, body):
        return self._quantifier(False, meta, binder, domain, body)

    def binder(self, meta, *names):
        seen: set[str] = set()
        for tok in names:
            if str(tok) in seen:
                raise self._err(f"the variable '{tok}' is bound twice", _token_span(tok))
            seen.add(str(tok))
        return tuple(str(t) for t in names), _span_of(meta)

    def domain_name(self, meta, tok):
        return ast.DomainName(str(tok), _token_span(tok))

    def domain_list(self, meta, *items):
        return ast.DomainList(tuple(i for i in items if i is not None), _span_of(meta))

    def domain_call(self, meta, tok, *lists):
        if str(tok) != "zip":
            raise self._err(
                f"unknown list function '{tok}'{did_you_mean(str(tok), ['zip'])}; a list is a "
                "group's name, a variable, [a, b, ...] or zip(list, list, ...)",
                _token_span(tok),
            )
        if len(lists) < 2:
            raise self._err("zip() pairs up two or more lists", _span_of(meta))
        return ast.DomainZip(tuple(lists), _span_of(meta))

    # -- arithmetic
    def _binary(self, op, meta, left, right):
        return ast.BinaryOp(op, self._expr(left, f"'{op}'"), self._expr(right, f"'{op}'"),
                            _span_of(meta))

    def add(self, meta, a, b):
        return self._binary("+", meta, a, b)

    def sub(self, meta, a, b):
        return self._binary("-", meta, a, b)

    def mul(self, meta, a, b):
        return self._binary("*", meta, a, b)

    def div(self, meta, a, b):
        return self._binary("/", meta, a, b)

    def pow(self, meta, a, b):
        return self._binary("^", meta, a, b)

    def neg(self, meta, a):
        a = self._expr(a, "unary '-'")
        if isinstance(a, ast.Number):
            return ast.Number(-a.value, _span_of(meta))
        return ast.Negate(a, _span_of(meta))

    def predicate(self, meta, left, rel, right):
        return ast.Predicate(
            self._expr(left, f"'{rel}'"), str(rel), self._expr(right, f"'{rel}'"), _span_of(meta)
        )

    # -- boolean
    def not_(self, meta, a):
        return ast.Not(self._formula(a, "'not'"), _span_of(meta))

    def _nary(self, cls, op, meta, a, b):
        # Chains of the same operator merge (grouped ones too: (a and b) and c has three
        # operands); the larger chain absorbs the smaller, so any nesting costs O(n log n).
        a = a if isinstance(a, _Chain) and a.cls is cls else self._formula(a, op)
        b = b if isinstance(b, _Chain) and b.cls is cls else self._formula(b, op)
        left = _operands(a, cls)
        right = _operands(b, cls)
        if len(left) >= len(right):
            left.extend(right)
            merged = left
        else:
            right.extendleft(reversed(left))
            merged = right
        return _Chain(cls, merged, _span_of(meta))

    def and_(self, meta, a, b):
        return self._nary(ast.And, "'and'", meta, a, b)

    def or_(self, meta, a, b):
        return self._nary(ast.Or, "'or'", meta, a, b)

    def implies(self, meta, a, b):
        return ast.Implies(self._formula(a, "'implies'"), self._formula(b, "'implies'"),
                           _span_of(meta))

    def iff(self, meta, a, b):
        return ast.Iff(self._formula(a, "'iff'"), self._formula(b, "'iff'"), _span_of(meta))

    # -- temporal
    def interval(self, meta, lo, hi):
        span = _span_of(meta)
        lo_v, hi_v = lo.value, hi.value
        if math.isinf(lo_v):
            raise self._err("the lower bound of an interval must be finite", lo.span)
        if hi_v < lo_v:
            raise self._err(
                f"empty interval [{_fmt(lo_v)}, {_fmt(hi_v)}]: the upper bound is below the lower",
                span,
            )
        return ast.Interval(lo_v, hi_v, span)

    def _unary_temporal(self, cls, op, meta, interval, operand):
        return cls(self._interval(interval, meta), self._formula(operand, op), _span_of(meta))

    def eventually(self, meta, interval, a):
        return self._unary_temporal(ast.Eventually, "'eventually'", meta, interval, a)

    def always(self, meta, interval, a):
        return self._unary_temporal(ast.Always, "'always'", meta, interval, a)

    def once(self, meta, interval, a):
        return self._unary_temporal(ast.Once, "'once'", meta, interval, a)

    def historically(self, meta, interval, a):
        return self._unary_temporal(ast.Historically, "'historically'", meta, interval, a)

    def _binary_temporal(self, cls, op, meta, a, interval, b):
        return cls(
            self._interval(interval, meta),
            self._formula(a, op),
            self._formula(b, op),
            _span_of(meta),
        )

    def until(self, meta, a, interval, b):
        return self._binary_temporal(ast.Until, "'until'", meta, a, interval, b)

    def release(self, meta, a, interval, b):
        return self._binary_temporal(ast.Release, "'release'", meta, a, interval, b)

    def since(self, meta, a, interval, b):
        return self._binary_temporal(ast.Since, "'since'", meta, a, interval, b)


def _fmt(x: float) -> str:
    return "inf" if math.isinf(x) else f"{x:g}"


#: Time units of interval bounds, as rtamt writes them, in seconds (a bare number is seconds).
TIME_UNITS: dict[str, float] = {"ms": 1e-3, "s": 1.0, "min": 60.0, "h": 3600.0}

#: Spellings people reach for, and the unit they mean.
_UNIT_ALIASES = {
    "sec": "s", "secs": "s", "second": "s", "seconds": "s",
    "msec": "ms", "msecs": "ms", "millisecond": "ms", "milliseconds": "ms",
    "m": "min", "mins": "min", "minute": "min", "minutes": "min",
    "hr": "h", "hrs": "h", "hour": "h", "hours": "h",
}


def _check_unit(unit: str, span: ast.Span, error) -> None:
    """A located SpecError (with a suggestion) for an unknown time unit."""
    if unit in TIME_UNITS:
        return
    alias = _UNIT_ALIASES.get(unit) or _UNIT_ALIASES.get(unit.lower())
    hint = f" (did you mean '{alias}'?)" if alias else did_you_mean(unit, list(TIME_UNITS))
    raise error(
        f"unknown time unit '{unit}'{hint}; interval bounds take ms, s, min or h "
        "(a bare number is seconds)",
        span,
    )


def _to_seconds(value: float, unit: str) -> float:
    """``value`` in a known ``unit`` converted to seconds (ms divides: 100ms is exactly 0.1)."""
    return value / 1000.0 if unit == "ms" else value * TIME_UNITS[unit]


def resolve_references(
    node: ast.Formula,
    formulas: Mapping[str, ast.Formula],
    *,
    text: str | None = None,
    source: str | None = None,
) -> ast.Formula:
    """Replace each :class:`ast.FormulaRef` by the named formula; unknown names are errors."""
    import dataclasses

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
        raise _located(msg, node.span, text or "", source)
    if isinstance(node, (ast.Predicate, ast.Constant)):
        return node
    changes = {}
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
