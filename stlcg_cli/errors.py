"""Errors raised for bad user input: specs, traces and (later) mission files."""

from __future__ import annotations

import re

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
        head = printable(head, lines=False)
        if self.text is None or self.line is None:
            return head
        lines = self.text.splitlines() or [""]
        if not 1 <= self.line <= len(lines):
            return head
        raw = lines[self.line - 1].expandtabs(1)
        col = max(1, self.column or 1)
        src, col = _echoed(raw, col)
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


#: Characters that end a line for some reader (CR, LF, VT, FF, the file, group and record
#: separators, NEL, LINE and PARAGRAPH SEPARATOR), other C0 and C1 controls, DEL, and lone
#: surrogates (no encoding can write them).
_UNPRINTABLE = re.compile("[\x00-\x08\x0a-\x1f\x7f-\x9f\u2028\u2029\ud800-\udfff]")
#: A line a CI runner would read as a command: GitHub Actions trims leading whitespace, then
#: looks for ``::`` (``::error file=...::message``).
_COMMAND = re.compile(r"^(\s*)::")


def _escape(match: re.Match[str]) -> str:
    code = ord(match.group())
    return {0x0A: "\\n", 0x0D: "\\r"}.get(code) or (
        f"\\x{code:02x}" if code <= 0xFF else f"\\u{code:04x}")


def _echoed(line: str, column: int) -> tuple[str, int]:
    """A source line as an error shows it (see :func:`printable`) and where its 1-based
    ``column`` is then."""
    shown = _UNPRINTABLE.sub(_escape, line)
    before = _UNPRINTABLE.sub(_escape, line[:column - 1])
    command = _COMMAND.match(shown)
    if command is None:
        return shown, len(before) + 1
    blanks = command.end(1)
    shown = shown[:blanks] + "\\" + shown[blanks:]
    return shown, len(before) + 1 + (len(before) >= blanks)


def printable(text: str, *, lines: bool = True, leading: bool = True) -> str:
    """User text made safe to print in a message: control characters, line breaks other than
    the message's own and lone surrogates are written as escapes (``\\n``, ``\\x1b``,
    ``\\ud800``), and a line that would begin with ``::`` (after blanks) gets a backslash
    first, so that no printed line is ever a workflow command it did not mean to be.

    With ``lines`` (the default) each ``\\n``-separated line is treated on its own (a paragraph
    of several lines); without, ``\\n`` is escaped too. ``leading=False`` leaves a leading
    ``::`` alone (for a fragment that will not begin a line).
    """
    if lines and "\n" in text:
        return "\n".join(printable(part, lines=False, leading=leading)
                         for part in text.split("\n"))
    text = _UNPRINTABLE.sub(_escape, text)
    if leading:
        text = _COMMAND.sub(r"\1\\::", text)
    return text


class SettingError(SpecError):
    """A planner setting out of its domain; ``setting`` names it (``PlannerSettings``'s
    field), so a caller can say where it came from (the CLI adds its option)."""

    def __init__(self, message: str, setting: str) -> None:
        super().__init__(message)
        self.setting = setting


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
