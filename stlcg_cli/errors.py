"""Errors raised for bad user input: specs, traces and (later) mission files."""

from __future__ import annotations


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
        src = lines[self.line - 1]
        col = max(1, self.column or 1)
        caret = " " * (col - 1) + "^"
        return f"{head}\n    {src.expandtabs(1)}\n    {caret}"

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


def did_you_mean(name: str, candidates: list[str] | tuple[str, ...] | set[str]) -> str:
    """A ' (did you mean X?)' suffix naming the closest candidate, or '' if none is close."""
    import difflib

    close = difflib.get_close_matches(name, sorted(candidates), n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""
