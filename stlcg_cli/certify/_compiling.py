"""How the certifier's programs are compiled.

They are large (a bound for every predicate at every step, branch-and-bound batches) and
cheap to run, so their XLA compile time, not their run time, is what a user waits for:
LLVM's optimisation level 0 roughly halves the compile time of a certification and costs
little at run time. The planner's programs run long and keep the default level.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import jax

from ..jaxsetup import ONCE_OPTIONS

#: XLA options of every program the certifier compiles.
COMPILER_OPTIONS: dict[str, Any] = ONCE_OPTIONS


def jit(fn: Callable[..., Any]) -> Callable[..., Any]:
    """``jax.jit`` with the certifier's compiler options."""
    return jax.jit(fn, compiler_options=COMPILER_OPTIONS)
