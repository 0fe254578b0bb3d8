"""Exit codes and the one place that maps library errors to messages and codes."""

from __future__ import annotations

import contextlib
import errno
import os
import sys
import traceback
from collections.abc import Callable
from functools import wraps
from typing import Any, TypeVar

import typer

from ..errors import NumericalError, SpecError, printable
from ..verdicts import PlanStatus, Verdict

OK = 0  #: success; the spec is satisfied
VIOLATED = 1  #: the spec is violated, or a counterexample was found
BAD_INPUT = 2  #: bad input: a spec, trace, mission or plan that cannot be used
FAILURE = 3  #: solver or numerical failure
INCONCLUSIVE = 4  #: certification ran out of budget before proving or refuting the spec
INTERRUPTED = 130  #: SIGINT (Ctrl-C): 128 + 2, the shell convention
TERMINATED = 143  #: SIGTERM: 128 + 15
BROKEN_PIPE = 141  #: stdout closed by the reader (``| head``): 128 + SIGPIPE, silently


#: The exit code of every verdict and plan status (the one mapping; commands look it up).
EXIT_CODES: dict[Verdict | PlanStatus, int] = {
    Verdict.SATISFIED: OK,
    Verdict.CERTIFIED: OK,
    Verdict.VIOLATED: VIOLATED,
    Verdict.INCONCLUSIVE: INCONCLUSIVE,
    PlanStatus.ROBUST: OK,
    PlanStatus.NOT_ROBUST: VIOLATED,
    PlanStatus.INFEASIBLE: VIOLATED,
    PlanStatus.FAILED: FAILURE,
}


def exit_code(answer: Verdict | PlanStatus) -> int:
    """The process exit code for a command whose result is ``answer``."""
    return EXIT_CODES[answer]


def exit_with(answer: Verdict | PlanStatus) -> typer.Exit:
    """The Exit to raise for ``answer``."""
    return typer.Exit(exit_code(answer))


class Terminated(BaseException):
    """Raised by the SIGTERM handler so that ``finally`` blocks and the atomic writer's
    clean-up run before the process exits 143."""

F = TypeVar("F", bound=Callable[..., Any])


def debug_enabled() -> bool:
    return os.environ.get("STLPLAN_DEBUG", "") not in ("", "0")


def fail(message: str, code: int = BAD_INPUT) -> typer.Exit:
    """Print an error paragraph to stderr (user text in it made printable: no control
    characters, no line that reads as a CI workflow command) and return the Exit to raise."""
    print(f"error: {printable(message)}", file=sys.stderr)
    return typer.Exit(code)


def handle_errors(fn: F) -> F:
    """Run a command, turning library errors into a message on stderr and an exit code."""

    @wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        safe_streams()
        try:
            return fn(*args, **kwargs)
        except (typer.Exit, typer.Abort):
            raise
        except KeyboardInterrupt:
            raise fail("interrupted", INTERRUPTED) from None
        except Terminated:
            raise fail("terminated", TERMINATED) from None
        except BrokenPipeError:
            silence_stdout()
            raise typer.Exit(BROKEN_PIPE) from None
        except OSError as err:
            if err.errno not in _OUTPUT_ERRNOS:
                raise _unexpected(err) from None
            # the output could not be written: a full disk (or /dev/full), a quota, a
            # read-only or failing file system; not a bug, so no traceback hint
            silence_stdout()
            where = f" {printable(str(err.filename), lines=False)}" if err.filename else ""
            raise fail(f"cannot write the output{where}: {err.strerror or err}",
                       FAILURE) from None
        except SpecError as err:
            if debug_enabled():
                traceback.print_exc()
            raise fail(str(err), BAD_INPUT) from None
        except NumericalError as err:  # NaN: no verdict either way
            if debug_enabled():
                traceback.print_exc()
            raise fail(str(err), FAILURE) from None
        except Exception as err:  # a bug or a numerical failure: say so, exit 3
            raise _unexpected(err) from None

    return wrapper  # type: ignore[return-value]


#: errno values that mean "the output cannot be written" rather than a bug.
_OUTPUT_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS, errno.EIO}


def _unexpected(err: BaseException) -> typer.Exit:
    """Exit 3 for an exception no rule expected (a bug, or a numerical failure)."""
    if debug_enabled():
        traceback.print_exception(err)
    return fail(f"{type(err).__name__}: {err} (set STLPLAN_DEBUG=1 for a traceback)", FAILURE)


def safe_streams() -> None:
    """Make stdout and stderr print any text: a character their encoding cannot hold (a
    non-ASCII mission name under ``PYTHONIOENCODING=ascii``, a lone surrogate) is written as
    a backslash escape instead of raising UnicodeEncodeError."""
    for stream in (sys.stdout, sys.stderr):
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is not None:
            with contextlib.suppress(ValueError, OSError, TypeError, AttributeError):
                reconfigure(errors="backslashreplace")


def standard_streams() -> None:
    """Give the process all three standard streams before anything else opens a file.

    A stream closed by the caller (``2>&-``) leaves its descriptor free: the next file
    opened (a plan file's temporary) would get it, and whatever writes to that descriptor
    (an XLA log line) would land in the file; Python also sets ``sys.stderr`` to None, and
    ``print(file=None)`` then writes error messages to stdout, into ``--json`` output. Each
    closed descriptor is pointed at the null device instead, and ``sys.stdout`` /
    ``sys.stderr`` are rebuilt on it where Python gave up on them.
    """
    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            with contextlib.suppress(OSError):
                null = os.open(os.devnull, os.O_RDWR)
                if null != fd:
                    os.dup2(null, fd)
                    os.close(null)
    for name, fd in (("stdout", 1), ("stderr", 2)):
        if getattr(sys, name) is None:
            with contextlib.suppress(OSError):
                # the process's stream from now on: never closed, so no context manager
                stream = open(fd, "w", closefd=False, errors="backslashreplace")  # noqa: SIM115
                setattr(sys, name, stream)
    safe_streams()


def flush_stdout() -> int | None:
    """Flush stdout now, while a failure can still be reported: None if it worked, else the
    exit code (BROKEN_PIPE when the reader went away, FAILURE when the output cannot be
    written, e.g. to a full disk or ``/dev/full``, said on stderr). Afterwards stdout points
    at the null device, so the interpreter's own final flush cannot fail again."""
    try:
        if sys.stdout is not None:
            sys.stdout.flush()
        return None
    except BrokenPipeError:
        silence_stdout()
        return BROKEN_PIPE
    except OSError as err:
        silence_stdout()
        with contextlib.suppress(OSError, ValueError):
            print(f"error: cannot write to standard output: {err.strerror or err}",
                  file=sys.stderr)
            sys.stderr.flush()
        return FAILURE


def silence_stdout() -> None:
    """After a broken pipe, point stdout at /dev/null so the interpreter's final flush does
    not fail again (the Python documentation's recipe)."""
    with contextlib.suppress(OSError, ValueError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())


def install_signal_handlers() -> None:
    """SIGTERM raises :class:`Terminated` in the main thread (clean-up, then exit 143)."""
    import signal

    def on_term(signum: int, frame: object) -> None:
        raise Terminated()

    # ValueError: not the main thread; OSError: a platform without SIGTERM
    with contextlib.suppress(ValueError, OSError):
        signal.signal(signal.SIGTERM, on_term)
