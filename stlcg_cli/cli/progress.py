"""Progress display on stderr: a rich bar on a terminal, nothing otherwise."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def round_progress(total: int, quiet: bool) -> Iterator:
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

        def update(entry) -> None:
            bar.update(
                task,
                completed=entry.round,
                description=f"objective {entry.objective:.4g}, worst exact rho "
                f"{entry.worst_rho:.4g} ({entry.examples} examples)",
            )

        yield update


@contextmanager
def box_progress(quiet: bool, after: float = 2.0) -> Iterator:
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
