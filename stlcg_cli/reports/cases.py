"""The generic test case every CI report is built from."""

from __future__ import annotations

from dataclasses import dataclass, field

PASSED = "passed"
FAILED = "failed"
ERROR = "error"
OUTCOMES = (PASSED, FAILED, ERROR)


@dataclass(frozen=True)
class Case:
    """One checked item (a named formula, the spec, a constraint, a file) and its outcome.

    ``outcome`` is ``passed``, ``failed`` (the item was checked and does not hold) or ``error``
    (it could not be checked: bad input). ``message`` is one line, ``details`` free text;
    ``kind`` names the failure (``violated``, ``spec-error``, ...). ``file``, ``line`` and
    ``column`` locate the item in its source (1-based), when known.
    """

    name: str
    classname: str
    outcome: str = PASSED
    message: str = ""
    details: str = ""
    kind: str = ""
    file: str | None = None
    line: int | None = None
    column: int | None = None
    seconds: float = 0.0
    properties: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.outcome not in OUTCOMES:
            raise ValueError(f"outcome must be one of {OUTCOMES}, got {self.outcome!r}")

    @property
    def location(self) -> str:
        """``file:line:column`` (as much of it as is known), or ''."""
        parts = [str(p) for p in (self.file, self.line, self.column) if p is not None]
        return ":".join(parts)


@dataclass(frozen=True)
class Suite:
    """A named group of cases: one command's run on one input."""

    name: str
    cases: tuple[Case, ...]
    properties: dict[str, str] = field(default_factory=dict)
    seconds: float = 0.0

    @property
    def failures(self) -> int:
        return sum(c.outcome == FAILED for c in self.cases)

    @property
    def errors(self) -> int:
        return sum(c.outcome == ERROR for c in self.cases)
