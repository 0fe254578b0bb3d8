"""Errors raised for bad user input: specs, traces and (later) mission files."""

from __future__ import annotations

#: Characters of a source line shown above the caret.
_SHOWN = 120
#: Longest message kept whole; the rest is replaced by a count (a 1 MB token is not echoed).
_MESSAGE = 2000


class SpecError(ValueError):
    """A located problem in user input: a message plus, when known, file, line and column.

    ``str(error)`` is a self-contained paragraph: ``file:line:column: message`` followed by the
    offending source line and a caret under the column.
    """

    def __init__(
        self,
        message: str,
        *,
        text: str | None = None,
        line: int | None = None,
        column: int | None = None,
        source: str | None = None,
    ) -> None:
        if len(message) > _MESSAGE:
            message = f"{message[:_MESSAGE]}... ({len(message) - _MESSAGE:,} more characters)"
        self.message = message
        self.text = text
        self.line = line
        self.column = column
        self.source = source
        super().__init__(self._render())

    def _render(self) -> str:
        where = [str(p) for p in (self.source, self.line, self.column) if p is not None]
        head = f"{':'.join(where)}: {self.message}" if where else self.message
        if self.text is None or self.line is None:
            return head
        lines = self.text.splitlines() or [""]
        if not 1 <= self.line <= len(lines):
            return head
        src = lines[self.line - 1].expandtabs(1)
        col = max(1, self.column or 1)
        if len(src) > _SHOWN:  # show a window around the column, not a 1 MB line
            start = max(0, min(col - 1 - _SHOWN // 2, len(src) - _SHOWN))
            window = src[start:start + _SHOWN]
            prefix = "..." if start > 0 else ""
            suffix = "..." if start + _SHOWN < len(src) else ""
            src, col = prefix + window + suffix, col - start + len(prefix)
        caret = " " * (col - 1) + "^"
        return f"{head}\n    {src}\n    {caret}"

    def with_source(self, source: str) -> SpecError:
        """The same error, attributed to a file (or other named source)."""
        return SpecError(
            self.message, text=self.text, line=self.line, column=self.column, source=source
        )

    def shifted(self, text: str, line: int, column: int, source: str | None = None) -> SpecError:
        """The same error placed inside a larger document (a spec embedded in a YAML file).

        ``line`` and ``column`` are where this error's text starts in ``text``.
        """
        if self.line is None:
            return SpecError(self.message, text=text, line=line, column=column, source=source)
        new_line = line + self.line - 1
        new_col = (column + (self.column or 1) - 1) if self.line == 1 else (self.column or 1)
        return SpecError(self.message, text=text, line=new_line, column=new_col, source=source)


class NumericalError(ArithmeticError):
    """A computation gave NaN (or another value that is no verdict): exit 3, not a verdict.

    ``str(error)`` names what failed and, when known, where (file:line:column and a caret).
    """

    def __init__(self, message: str) -> None:
        self.message = message
        super().__init__(message)


def did_you_mean(name: str, candidates: list[str] | tuple[str, ...] | set[str]) -> str:
    """A ' (did you mean X?)' suffix naming the closest candidate, or '' if none is close."""
    import difflib

    if len(name) > 100:  # nothing is close to a very long name, and difflib is quadratic
        return ""
    close = difflib.get_close_matches(name, sorted(candidates), n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""
