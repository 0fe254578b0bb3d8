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
    from .exits import (
        BROKEN_PIPE,
        FAILURE,
        INTERRUPTED,
        TERMINATED,
        flush_stdout,
        install_signal_handlers,
        silence_stdout,
        standard_streams,
    )

    standard_streams()
    install_signal_handlers()
    stdout = sys.stdout, _stdout_identity()
    try:
        direct = parse_eval_args(sys.argv[1:])
        if direct is not None:  # a plain eval command line: skip Typer's (pydantic) coercion
            sys.exit(run_eval(direct))
        app()
    except SystemExit as done:
        code = done.code
        if code == 1 and _click_saw_a_broken_pipe(stdout):
            code = BROKEN_PIPE  # click exits 1 when its own output (--help) hits one
        failed = flush_stdout()
        if failed is not None and code not in (INTERRUPTED, TERMINATED):
            code = failed
        if code in (INTERRUPTED, TERMINATED, BROKEN_PIPE):
            # Clean-up already ran (finally blocks, the atomic writer); skip the interpreter's
            # teardown, where XLA's threads can crash a process stopped mid-computation.
            import contextlib
            import os

            with contextlib.suppress(OSError, ValueError):
                sys.stderr.flush()
            os._exit(int(code))
        raise SystemExit(code) from None
    except OSError as err:
        # Only click's own output (help, usage) reaches here: every command turns its errors
        # into exit codes itself. The output could not be written (a pipe, a full disk).
        import contextlib
        import os

        silence_stdout()
        broken = isinstance(err, BrokenPipeError)
        if not broken:
            with contextlib.suppress(OSError, ValueError):
                print(f"error: cannot write to standard output: {err.strerror or err}",
                      file=sys.stderr)
                sys.stderr.flush()
        os._exit(BROKEN_PIPE if broken else FAILURE)


def _stdout_identity() -> tuple[int, int, int] | None:
    """What file descriptor 1 is (device, inode, special device), or None."""
    import os

    try:
        info = os.fstat(1)
    except OSError:
        return None
    return info.st_dev, info.st_ino, info.st_rdev


def _click_saw_a_broken_pipe(before: tuple[object, tuple[int, int, int] | None]) -> bool:
    """Whether the help and usage output (Typer's copy of click, and rich) hit a broken pipe
    and exited 1: click then wraps the stream it had, rich points descriptor 1 at the null
    device. The shell convention, and ours for commands, is 141."""
    import os

    stream, identity = before
    if sys.stdout is not stream and getattr(sys.stdout, "wrapped", None) is stream:
        return True
    try:
        null = os.stat(os.devnull)
    except OSError:
        return False
    now = _stdout_identity()
    null_identity = (null.st_dev, null.st_ino, null.st_rdev)
    return identity != null_identity and now == null_identity


if __name__ == "__main__":
    main()
