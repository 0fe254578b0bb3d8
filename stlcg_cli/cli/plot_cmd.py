"""`stlplan plot PLAN_OR_BENCH_DIR -o FILE.png`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .exits import handle_errors


@handle_errors
def plot(
    target: Annotated[Path, typer.Argument(metavar="PLAN_OR_BENCH_DIR", help="A plan file, or "
                      "a folder written by `stlplan bench`.")],
    output: Annotated[Path, typer.Option("--output", "-o", help="PNG file to write.")],
) -> None:
    """Draw a plan (trajectories, regions, robustness over time) or a bench folder."""
    from ..io import check_output
    from ..jaxsetup import init_jax

    check_output(output, "figure", inputs=[target])

    init_jax(x64=True)
    from ..plots.figures import plot as draw

    kind = draw(target, output)
    from ..errors import printable

    print(f"wrote {printable(str(output), lines=False)} ({kind})")
