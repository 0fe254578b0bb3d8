"""Parse STL text into the AST of :mod:`stlcg_cli.stl.ast`, with located errors."""

from __future__ import annotations

import hashlib
import math
import os
from collections.abc import Mapping
from functools import lru_cache
from importlib import resources
from pathlib import Path

from lark import Lark, Token, Transformer, Tree, v_args
from lark import __version__ as lark_version
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, VisitError

from ..errors import SpecError, did_you_mean
from . import ast

_TOKEN_NAMES = {
    "LPAR": "'('",
    "RPAR": "')'",
    "LSQB": "'['",
    "RSQB": "']'",
    "COMMA": "','",
    "NUMBER": "a number",
    "NAME": "a name",
    "REL": "a comparison (< <= > >=)",
    "PLUS": "'+'",
    "MINUS": "'-'",
    "STAR": "'*'",
    "SLASH": "'/'",
    "CIRCUMFLEX": "'^'",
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
) -> ast.Formula:
    """Parse STL text into a formula.

    ``formulas`` maps names to already-parsed formulas that the text may refer to by name
    (``reach and speed_limit``); references to them are replaced by the formulas themselves.
    With ``resolve=False`` references stay as :class:`ast.FormulaRef` nodes (for callers that
    order named formulas by their dependencies first). Raises :class:`SpecError` with line,
    column and a caret for any problem.
    """
    tree = _parse_tree(text, source)
    node = _build(tree, text, source)
    if not isinstance(node, ast.FORMULA_TYPES):
        raise _located(
            "expected a formula (e.g. 'x > 0'), found an arithmetic expression",
            node.span,
            text,
            source,
        )
    if not resolve:
        return node
    return resolve_references(node, formulas or {}, text=text, source=source)


def parse_expression(text: str, *, source: str | None = None) -> ast.Expr:
    """Parse an arithmetic expression (a mission's signal definition such as ``norm(px, py)``)."""
    tree = _parse_tree(text, source)
    node = _build(tree, text, source)
    if isinstance(node, ast.FormulaRef):
        return ast.Name(node.name, node.span)
    if not isinstance(node, ast.EXPRESSION_TYPES):
        raise _located(
            "expected an arithmetic expression, found a formula", node.span, text, source
        )
    return node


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
    try:
        return _ToAst(text, source).transform(tree)
    except VisitError as err:
        if isinstance(err.orig_exc, SpecError):
            raise err.orig_exc from None
        raise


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
    expected = sorted(
        {_TOKEN_NAMES.get(e, _keyword_name(e)) for e in (getattr(err, "expected", None) or [])}
    )
    if expected:
        if len(expected) > 8:
            expected = [*expected[:8], "..."]
        message += "; expected " + ", ".join(expected)
    return SpecError(message, text=text, line=line, column=column, source=source)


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


def _kind(node) -> str:
    return "formula" if isinstance(node, ast.FORMULA_TYPES) else "expression"


@v_args(meta=True, inline=True)
class _ToAst(Transformer):
    """Builds AST nodes bottom-up, checking operand kinds (formula vs expression)."""

    def __init__(self, text: str, source: str | None) -> None:
        super().__init__()
        self.text = text
        self.source = source

    # -- helpers
    def _err(self, message: str, span: ast.Span | None) -> SpecError:
        return _located(message, span, self.text, self.source)

    def _formula(self, node, op: str):
        if isinstance(node, ast.Name):
            return ast.FormulaRef(node.name, node.span)
        if not isinstance(node, ast.FORMULA_TYPES):
            raise self._err(
                f"the operand of {op} must be a formula, not an arithmetic expression "
                "(compare it, e.g. 'x > 0')",
                node.span,
            )
        return node

    def _expr(self, node, op: str):
        if isinstance(node, ast.FormulaRef):
            return ast.Name(node.name, node.span)
        if not isinstance(node, ast.EXPRESSION_TYPES):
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

    def negative_bound(self, meta, tok):
        raise self._err(f"interval bounds are times from now and must be >= 0, got -{tok}",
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
        if fname not in ast.FUNCTIONS:
            raise self._err(
                f"unknown function '{fname}'{did_you_mean(fname, ast.FUNCTIONS)}; "
                f"known: {', '.join(sorted(ast.FUNCTIONS))}",
                _token_span(tok),
            )
        args = [self._expr(a, f"{fname}()") for a in (args or [])]
        arity = ast.FUNCTIONS[fname]
        if arity is not None and len(args) != arity:
            raise self._err(f"{fname}() takes {arity} argument, got {len(args)}", span)
        if arity is None and not args:
            raise self._err(f"{fname}() needs at least one argument", span)
        return ast.Call(fname, tuple(args), span)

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
        a, b = self._formula(a, op), self._formula(b, op)
        ops: list = []
        for x in (a, b):
            ops.extend(x.operands if isinstance(x, cls) else [x])
        return cls(tuple(ops), _span_of(meta))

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
