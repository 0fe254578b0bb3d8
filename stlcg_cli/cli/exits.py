"""Exit codes and the one place that maps library errors to messages and codes."""

from __future__ import annotations

import os
import sys
import traceback
from collections.abc import Callable
from functools import wraps
from typing import Any, TypeVar

import typer

from ..errors import SpecError

OK = 0  #: success; the spec is satisfied
VIOLATED = 1  #: the spec is violated, or a counterexample was found
BAD_INPUT = 2  #: bad input: a spec, trace, mission or plan that cannot be used
FAILURE = 3  #: solver or numerical failure
INCONCLUSIVE = 4  #: certification ran out of budget before proving or refuting the spec

F = TypeVar("F", bound=Callable[..., Any])


def debug_enabled() -> bool:
    return os.environ.get("STLPLAN_DEBUG", "") not in ("", "0")


def fail(message: str, code: int = BAD_INPUT) -> typer.Exit:
    """Print an error paragraph to stderr and return the Exit to raise."""
    print(f"error: {message}", file=sys.stderr)
    return typer.Exit(code)


def handle_errors(fn: F) -> F:
    """Run a command, turning library errors into a message on stderr and an exit code."""

    @wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except (typer.Exit, typer.Abort, KeyboardInterrupt):
            raise
        except SpecError as err:
            if debug_enabled():
                traceback.print_exc()
            raise fail(str(err), BAD_INPUT) from None
        except Exception as err:  # a bug or a numerical failure: say so, exit 3
            if debug_enabled():
                traceback.print_exc()
            raise fail(
                f"{type(err).__name__}: {err} (set STLPLAN_DEBUG=1 for a traceback)", FAILURE
            ) from None

    return wrapper  # type: ignore[return-value]
