"""JAX process settings: float64 and the persistent compilation cache.

The CLI (and the benchmark runner, whose trials are CLI-like processes) call :func:`init_jax`
once per process; library callers keep JAX's defaults unless they call it themselves.
"""

from __future__ import annotations

import os
from pathlib import Path


def cache_dir() -> Path:
    """Where compiled XLA programs are kept between runs ($STLPLAN_CACHE_DIR overrides)."""
    if "STLPLAN_CACHE_DIR" in os.environ:
        return Path(os.environ["STLPLAN_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "stlplan" / "jax"


def init_jax(*, x64: bool = False) -> None:
    """Enable the persistent compilation cache (unless STLPLAN_NO_CACHE=1) and set precision."""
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
