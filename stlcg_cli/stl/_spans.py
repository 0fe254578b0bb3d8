"""Source spans of parse-tree nodes and tokens, and errors located at a span."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from ..errors import SpecError
from . import ast

if TYPE_CHECKING:
    from lark import Token
    from lark.tree import Meta

#: A located error maker: (message, span) -> SpecError (span None: no position known).
ErrorFn = Callable[[str, "ast.Span | None"], SpecError]


def located(message: str, span: ast.Span | None, text: str, source: str | None) -> SpecError:
    """A SpecError at ``span`` of ``text`` (unlocated when the span is None)."""
    if span is None:
        return SpecError(message, source=source)
    return SpecError(message, text=text, line=span.line, column=span.column, source=source)


def span_of(meta: Meta) -> ast.Span | None:
    """The span a rule's match covers (None for an empty match)."""
    if getattr(meta, "empty", True):
        return None
    return ast.Span(
        meta.line, meta.column, meta.end_line, meta.end_column, meta.start_pos, meta.end_pos
    )


def token_span(tok: Token) -> ast.Span:
    """The span of one token (the lexer sets every position; the fallbacks never apply)."""
    line = tok.line or 1
    column = tok.column or 1
    return ast.Span(
        line,
        column,
        tok.end_line or line,
        tok.end_column or column,
        tok.start_pos or 0,
        tok.end_pos or 0,
    )
