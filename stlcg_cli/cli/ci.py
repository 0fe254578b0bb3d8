"""The --junit FILE and --github options shared by check, verify, falsify and certify."""

from __future__ import annotations

import sys
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated

import typer

from ..errors import SpecError, printable
from ..reports.cases import Case, Suite
from ..reports.outcomes import error_case

JunitOption = Annotated[Path | None, typer.Option(
    "--junit", metavar="FILE", help="Write a JUnit XML report (one test case per named formula "
    "and the spec) for CI systems.")]
GithubOption = Annotated[bool, typer.Option(
    "--github", help="Print GitHub Actions ::error commands pointing at the mission file's "
    "line and column of each failing formula (on stderr with --json).")]


@dataclass
class Reporter:
    """Collects suites for one command run and emits the reports that were asked for."""

    command: str
    junit: Path | None
    github: bool
    as_json: bool = False
    suites: list[Suite] = field(default_factory=list)
    warnings: list[SpecError] = field(default_factory=list)

    def check_target(self, inputs: Sequence[str | Path] = (),
                     others: Mapping[str, Path | None] | None = None) -> None:
        """Refuse a --junit target that cannot be written, is an input or is another output
        (``others``: option -> path) of the command, before any work is done."""
        if self.junit is not None:
            from ..io import check_output

            check_output(self.junit, "JUnit report", inputs=inputs, option="--junit",
                         others=others)

    @property
    def wanted(self) -> bool:
        return self.junit is not None or self.github

    def add(self, name: str, cases: Sequence[Case], **properties: object) -> None:
        self.suites.append(Suite(f"{self.command} {name}", tuple(cases),
                                 {k: str(v) for k, v in properties.items() if v is not None}))

    def warn(self, warnings: Sequence[SpecError]) -> None:
        """Print located warnings on stderr now; --github turns them into ::warning too."""
        for w in warnings:
            print(f"warning: {printable(str(w))}", file=sys.stderr)
        self.warnings.extend(warnings)

    def emit(self) -> None:
        if self.junit is not None:
            from ..reports.junit import write_junit

            write_junit(self.junit, self.suites)
        if self.github:
            from ..reports.github import case_commands, workflow_command

            stream = sys.stderr if self.as_json else sys.stdout
            lines = [workflow_command("warning", w.message, file=w.source, line=w.line,
                                      column=w.column) for w in self.warnings]
            lines += case_commands([c for s in self.suites for c in s.cases])
            for line in lines:
                print(line, file=stream)


@contextmanager
def reporting(
    command: str, junit: Path | None, github: bool, *, as_json: bool = False,
    subject: str = "input", outputs: Mapping[str, Path | None] | None = None,
) -> Iterator[Reporter]:
    """A Reporter for a command; on bad input the reports get an error case (then exit 2).
    ``outputs`` are the command's other output files (option -> path), which the JUnit
    report may not be."""
    reporter = Reporter(command, junit, github, as_json)
    reporter.check_target([subject], outputs)
    try:
        yield reporter
    except SpecError as err:
        if reporter.wanted:
            reporter.add(subject, [error_case(err, subject, f"stlplan.{command}")])
            reporter.emit()
        raise
    except typer.Exit:
        reporter.emit()
        raise
    reporter.emit()
