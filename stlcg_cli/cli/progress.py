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
