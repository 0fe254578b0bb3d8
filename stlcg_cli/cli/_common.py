"""Helpers shared by the CLI commands (private to ``stlcg_cli.cli``).

Reading spec arguments and ``--chi`` options, progress displays on stderr, and the text
renderings that more than one command prints. Commands import these from here, never from
each other.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import SpecError, printable
from ..io import read_text_file
from ..mission.chifile import read_chi_file as read_chi_file

if TYPE_CHECKING:
    from ..stl import ast

# -- spec arguments -------------------------------------------------------------------------

def read_spec(argument: str) -> tuple[str, str | None]:
    """The spec text and its source file (None for a literal) from a CLI argument."""
    if argument.startswith("@"):
        path = Path(argument[1:])
        return read_text_file(path, "spec file"), str(path)
    return argument, None


def load_spec(argument: str) -> tuple[ast.Formula, str, str | None]:
    """Parse a CLI spec argument; returns the formula, its text and its source."""
    from ..stl.parser import parse_formula

    text, source = read_spec(argument)
    return parse_formula(text, source=source), text, source


def warn_traps(formula: ast.Formula, text: str | None, source: str | None) -> None:
    """Print a located warning on stderr for each trap in the formula (``a == b``)."""
    from ..stl.traps import formula_warnings

    for warning in formula_warnings(formula, text=text, source=source):
        print(f"warning: {printable(str(warning))}", file=sys.stderr)


# -- --chi options ----------------------------------------------------------------------------

def parse_assignments(items: list[str]) -> dict[str, float]:
    """``NAME=VALUE`` strings to a dict; SpecError for malformed ones."""
    out: dict[str, float] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise SpecError(f"--chi expects NAME=VALUE, got {item!r}")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise SpecError(f"--chi {item!r}: {value!r} is not a number") from None
        if not math.isfinite(out[name.strip()]):
            raise SpecError(f"--chi {item!r}: the value must be finite")
    return out


# -- progress on stderr -----------------------------------------------------------------------

@contextmanager
def round_progress(total: int, quiet: bool) -> Iterator[Callable[[Any], None]]:
    """Yield a callback(round) that advances a bar showing objective and worst case."""
    if quiet or not sys.stderr.isatty():
        yield lambda entry: None
        return
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    console = Console(stderr=True)
    with Progress(
        TextColumn("[bold]planning[/bold] {task.description}"),
        BarColumn(),
        TextColumn("round {task.completed}/{task.total}"),
        TimeElapsedColumn(),
        console=console,
        transient=False,
    ) as bar:
        task = bar.add_task("compiling...", total=total)

        def update(entry: Any) -> None:
            bar.update(
                task,
                completed=entry.round,
                description=f"objective {entry.objective:.4g}, worst exact rho "
                f"{entry.worst_rho:.4g} ({entry.examples} examples)",
            )

        yield update


@contextmanager
def box_progress(
    quiet: bool, after: float = 2.0
) -> Iterator[Callable[[int, float, float], None]]:
    """Yield a callback(boxes, lower, upper) that shows branch and bound's progress, once it
    has run for ``after`` seconds (short runs print nothing)."""
    if quiet or not sys.stderr.isatty():
        yield lambda boxes, lower, upper: None
        return
    import time

    from rich.console import Console
    from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    start = time.perf_counter()
    bar = Progress(
        SpinnerColumn(),
        TextColumn("[bold]certifying[/bold] {task.description}"),
        TimeElapsedColumn(),
        console=Console(stderr=True),
        transient=True,
    )
    task = None

    def update(boxes: int, lower: float, upper: float) -> None:
        nonlocal task
        if task is None:
            if time.perf_counter() - start < after:
                return
            bar.start()
            task = bar.add_task("", total=None)
        bar.update(task, description=f"{boxes} boxes, lower {lower:.4g}, upper {upper:.4g}, "
                   f"gap {upper - lower:.3g}")

    try:
        yield update
    finally:
        if task is not None:
            bar.stop()


# -- renderings -----------------------------------------------------------------------------

def constraint_lines(constraints: dict[str, Any]) -> list[str]:
    """One line per hard constraint: its worst margin, where, and whether it held."""
    lines = []
    for name, c in constraints.items():
        margin = c["worst_margin"]
        shown = "n/a" if margin is None else f"{margin:.6g}"
        verdict = "holds" if c["satisfied"] else "VIOLATED"
        chi = ", ".join(f"{k}={v:.6g}" for k, v in list(c["chi"].items())[:6])
        at = f" at {chi}" if chi else ""
        expr = printable(c["expr"], lines=False)
        lines.append(f"  constraint {name} ({expr}): worst margin {shown} ({verdict}), "
                     f"t = {c['time']:g} s{at}")
    return lines


def certify_summary_lines(doc: dict[str, Any]) -> list[str]:
    """The human summary of a certify document."""
    def num(x: float | None) -> str:
        return "n/a" if x is None else f"{x:.6g}"

    verdict = doc["verdict"]
    constrained = bool(doc.get("constraints"))
    holds = "the spec and every constraint hold" if constrained else "the spec holds"
    head = {"certified": f"CERTIFIED: {holds} for every chi in the box",
            "violated": "VIOLATED: a counterexample exists",
            "inconclusive": "INCONCLUSIVE: the budget ran out before a proof"}[verdict]
    lines = [
        f"{head}",
        f"  lower bound {num(doc['lower'])}, upper bound {num(doc['upper'])}, gap "
        f"{num(doc['gap'])}",
        f"  {doc['boxes']} boxes in {doc['seconds']:.1f} s ({doc['method']} bounds, stopped: "
        f"{doc['stop']})",
    ]
    lim = doc["limiting"]
    if lim["predicate"]:
        where = f" in '{lim['formula']}'" if lim["formula"] else ""
        lines.append(f"  limited by '{lim['predicate']}'{where} at t = {lim['time']:g} s")
    for name, value in doc["formulas_lower"].items():
        lines.append(f"  {num(value):>12}  {name} (lower bound on the worst box)")
    for name, c in doc.get("constraints", {}).items():
        lines.append(f"  constraint {name}: {c['verdict']}, margin lower bound {num(c['lower'])}"
                     f", upper bound {num(c['upper'])} ({c['boxes']} boxes)")
    if doc["counterexample"] is not None:
        shown = list(doc["counterexample"].items())
        lines.append("  counterexample " + ", ".join(f"{k}={v:.6g}" for k, v in shown[:12])
                     + (" ..." if len(shown) > 12 else ""))
    return lines
