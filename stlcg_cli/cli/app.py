"""The `stlplan` command: one Typer app joining the per-command modules."""

from __future__ import annotations

import sys

import typer

from .. import __version__
from .bench_cmd import bench
from .certify_cmd import certify
from .check import check
from .direct import parse_eval_args, run_eval
from .eval_cmd import eval_
from .falsify_cmd import falsify
from .models_cmd import models
from .plan_cmd import plan
from .plot_cmd import plot
from .simulate_cmd import simulate
from .verify_cmd import verify

app = typer.Typer(
    name="stlplan",
    help="Robust planning from Signal Temporal Logic specifications.\n\n"
    "Exit codes: 0 ok / spec satisfied, 1 spec violated or counterexample found, "
    "2 bad input, 3 solver or numerical failure, 4 certification inconclusive (budget ran "
    "out).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        print(f"stlplan {__version__}")
        raise typer.Exit(0)


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="Print the version and exit."),
) -> None:
    """Robust planning from Signal Temporal Logic specifications."""


app.command("check")(check)
app.command("eval")(eval_)
app.command("plan")(plan)
app.command("falsify")(falsify)
app.command("verify")(verify)
app.command("certify")(certify)
app.command("simulate")(simulate)
app.command("models")(models)
app.command("bench")(bench)
app.command("plot")(plot)


def main() -> None:
    """Console-script entry point."""
    from .exits import INTERRUPTED, TERMINATED, install_signal_handlers

    install_signal_handlers()
    try:
        direct = parse_eval_args(sys.argv[1:])
        if direct is not None:  # a plain eval command line: skip Typer's (pydantic) coercion
            sys.exit(run_eval(direct))
        app()
    except SystemExit as done:
        if done.code in (INTERRUPTED, TERMINATED):
            # Clean-up already ran (finally blocks, the atomic writer); skip the interpreter's
            # teardown, where XLA's threads can crash a process stopped mid-computation.
            import os

            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(int(done.code))
        raise


if __name__ == "__main__":
    main()
