"""JAX process settings: float64 and the persistent compilation cache.

The CLI (and the benchmark runner, whose trials are CLI-like processes) call :func:`init_jax`
once per process; library callers keep JAX's defaults unless they call it themselves.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

if TYPE_CHECKING:
    import jax

F = TypeVar("F", bound=Callable[..., Any])

#: XLA options for programs that are compiled to run once or a few times (a constant
#: discretisation, a gate's score, a plan's cost report, the certifier's bound programs):
#: LLVM's optimisation level 0 roughly halves their compile time, which is all a user waits
#: for, and costs little at run time. The planner's long-running loops keep the default.
ONCE_OPTIONS: dict[str, Any] = {"xla_backend_optimization_level": 0}


#: XLA options for the planner's long-running loops (the theta optimiser, the falsifier, the
#: multi-start batch) on the CPU: XLA:CPU's classic loop emitters instead of its MLIR fusion
#: emitters. Mission 1's optimiser then compiles in 1.30 s instead of 1.94 s (CPU time 2.2 s
#: instead of 3.5 s) and its 500 steps run in 0.48 s instead of 0.53 s; the falsifier compiles
#: in 1.28 s instead of 1.74 s and runs in 0.088 s instead of 0.098 s (one process each, same
#: machine). Results agree to rounding (the two emitters' exp and log differ in the last bits).
LOOP_OPTIONS: dict[str, Any] = {"xla_cpu_use_fusion_emitters": False}


@functools.cache
def loop_options() -> dict[str, Any]:
    """``LOOP_OPTIONS`` where the backend is the CPU and its XLA knows them, else none."""
    import jax

    if jax.default_backend() != "cpu":
        return {}
    try:  # an XLA without the option refuses it at compile time
        jax.jit(lambda x: x + 1, compiler_options=LOOP_OPTIONS).lower(0.0).compile()
    except Exception:
        return {}
    return dict(LOOP_OPTIONS)


def report_options() -> dict[str, Any]:
    """``ONCE_OPTIONS`` plus ``loop_options()``: for a run-once program whose results are only
    read, not built on (the search gate's score, a plan's cost report). Its compile is a
    third to a half shorter (mission 1 cold: 1.20 against 1.46 s and 0.18 against 0.43 s);
    its values may differ from the default's in the last bits. The constant discretisation,
    on which every rollout is built, keeps ``ONCE_OPTIONS`` so that plans stay as they were.
    """
    return {**ONCE_OPTIONS, **loop_options()}


def jit_once(fn: F, options: dict[str, Any] | None = None, **kwargs: Any) -> F:
    """``jax.jit`` for a program that runs once or a few times: compiled at LLVM O0 (with
    ``options`` instead of ``ONCE_OPTIONS`` where given)."""
    import jax

    chosen = ONCE_OPTIONS if options is None else options
    return jax.jit(fn, compiler_options=chosen, **kwargs)  # type: ignore[return-value]


def put(value: Any, dtype: Any = None) -> jax.Array:
    """A host value (NumPy array, list, scalar) as a JAX array on the default device.

    ``jnp.asarray`` of a NumPy array compiles and runs a copy program; a cold plan spent
    seconds of its critical path on such one-operation compiles, ``device_put`` compiles
    nothing. The dtype is canonicalised as ``jnp.asarray`` does (float64 becomes float32
    without x64); the array is never weakly typed.
    """
    import jax
    import numpy as np

    return jax.device_put(np.asarray(value, dtype))


def cache_dir() -> Path:
    """Where compiled XLA programs are kept between runs ($STLPLAN_CACHE_DIR overrides)."""
    if "STLPLAN_CACHE_DIR" in os.environ:
        return Path(os.environ["STLPLAN_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "stlplan" / "jax"


def init_jax(*, x64: bool = False) -> None:
    """Enable the persistent compilation cache (unless STLPLAN_NO_CACHE=1) and set precision.

    An entry of that cache is a hint, never a source of failure: one that cannot be read
    back (left truncated by a run killed while JAX wrote it) is deleted when it is found, and
    the program compiles as on a miss and is written again (:func:`_evict_damaged_entries`).
    """
    import jax

    if x64:
        jax.config.update("jax_enable_x64", True)
    if os.environ.get("STLPLAN_NO_CACHE", "") in ("", "0"):
        directory = cache_dir()
        try:
            directory.mkdir(parents=True, exist_ok=True)
        except OSError:
            return
        jax.config.update("jax_compilation_cache_dir", str(directory))
        jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
        jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
        _evict_damaged_entries()


def _evict_damaged_entries() -> None:
    """Make a damaged persistent-cache entry a miss that repairs itself.

    JAX reads an entry, and on any failure warns "Error reading persistent compilation cache
    entry" and compiles; but its cache never replaces a file that exists, so a truncated
    entry failed, and warned, in every later process. JAX has no public hook for this: the
    reader in ``jax._src.compilation_cache`` is wrapped so that a failed read deletes the
    entry's files and counts as a miss (JAX then compiles and writes the entry afresh). With
    a JAX whose internals differ, nothing is wrapped and JAX behaves as it always did.
    """
    try:
        from jax._src import compilation_cache
    except ImportError:
        return
    read = getattr(compilation_cache, "get_executable_and_time", None)
    if read is None or getattr(read, "evicts_damaged_entries", False):
        return

    def read_or_evict(cache_key: str, *args: Any, **kwargs: Any) -> Any:
        try:
            return read(cache_key, *args, **kwargs)
        except Exception as err:
            if type(err).__name__ == "CacheVerificationError":  # JAX's own checking mode
                raise
            _evict(cache_key)
            return None, None

    read_or_evict.evicts_damaged_entries = True  # type: ignore[attr-defined]
    compilation_cache.get_executable_and_time = read_or_evict


def _evict(cache_key: str) -> None:
    """Delete a persistent-cache entry's files (JAX's LRU cache names them KEY-cache and
    KEY-atime in the cache folder)."""
    import contextlib

    directory = _cache_folder()
    if not directory or not cache_key or "/" in cache_key or cache_key.startswith("."):
        return
    for suffix in ("-cache", "-atime"):
        with contextlib.suppress(OSError):
            (Path(directory) / f"{cache_key}{suffix}").unlink()


def _cache_folder() -> str | None:
    """The persistent compilation cache's folder in this process, if it has one."""
    import jax

    folder = getattr(jax.config, "jax_compilation_cache_dir", None)
    return str(folder) if folder else None
