"""Lowered programs kept between processes, so that a warm run compiles without tracing.

The persistent compilation cache (``_jax.init_jax``) saves XLA's work, but every process
still traces and lowers the Python of each program first: about 0.8 s for the planner's
optimiser and 0.7 s for the falsifier on mission 1. ``compile_kept`` keeps the lowering as
well, serialised with ``jax.export``, and a later process deserialises it and compiles it
(a hit in the persistent cache) without running the Python again.

A kept lowering is found by a key that names everything the program depends on: the
caller's identity (``mission_identity``: the mission's text, and the settings the caller
adds), the arguments' structure, shapes and dtypes, the source of this package and its
grammar, the JAX and jaxlib versions, the backend and the JAX flags that change a lowering.
Anything the key cannot name is traced as usual: a mission built in Python (no text), a
plugin's dynamics model (its code is not this package's), a process without the persistent
cache (library callers that did not call ``init_jax``, ``STLPLAN_NO_CACHE=1``), or a JAX
without serialisation (``flatbuffers`` missing).

A kept lowering is a hint, never a source of failure. Each file carries a SHA-256 of its
contents: a file that fails the check (a flipped byte, a truncated write), cannot be
deserialised, or whose program then fails to lower or compile is deleted, and the program is
traced and compiled as if nothing had been kept (and kept again). Files are written
atomically (temporary file, then rename).
"""

from __future__ import annotations

import functools
import hashlib
import threading
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from .io import write_atomic

if TYPE_CHECKING:
    from collections.abc import Callable as _Callable


class Mission(Protocol):
    """What a program's key reads of a mission (``mission.Mission`` has it)."""

    @property
    def text(self) -> str: ...

    @property
    def model(self) -> _HasDiscretize: ...


class _HasDiscretize(Protocol):
    @property
    def discretize(self) -> _Callable[..., Any]: ...

#: JAX flags that change what a function lowers to.
_FLAGS = ("jax_enable_x64", "jax_numpy_dtype_promotion", "jax_numpy_rank_promotion",
          "jax_default_matmul_precision", "jax_default_prng_impl")
_SUFFIX = ".jaxexport"
#: The first bytes of a kept file: this format, then the SHA-256 of the serialised program.
_MAGIC = b"stlplan-lowering-1\n"


@functools.cache
def source_digest() -> str:
    """SHA-256 of this package's Python source and its STL grammar."""
    from .grammar_file import grammar_text

    root = Path(__file__).resolve().parent
    digest = hashlib.sha256(grammar_text().encode())
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def mission_identity(mission: Mission, *parts: object) -> str | None:
    """The key of a program built from ``mission`` and ``parts`` (its settings, given as
    values whose ``repr`` names them), or None where no key can name it (no mission text,
    or a dynamics model from outside this package)."""
    module = getattr(mission.model.discretize, "__module__", "") or ""
    if not mission.text or not module.startswith("stlcg_cli."):
        return None
    return hashlib.sha256("\0".join([mission.text, *map(repr, parts)]).encode()).hexdigest()


def lowerings_dir() -> Path | None:
    """The folder of kept lowerings: ``lowerings/`` beside the persistent compilation cache, or
    None when the process has none."""
    import jax

    directory = getattr(jax.config, "jax_compilation_cache_dir", None)
    if not directory:
        return None
    return Path(directory) / "lowerings"


def register_output(cls: type, name: str) -> None:
    """Let ``jax.export`` serialise programs that return the NamedTuple ``cls``."""
    try:
        from jax import export

        export.register_namedtuple_serialization(cls, serialized_name=name)
    except (ImportError, ValueError):  # no export, or registered already (a reload)
        pass


def _signature(args: tuple[Any, ...]) -> str:
    """The arguments' structure, shapes, dtypes and weak types."""
    import jax

    leaves, tree = jax.tree.flatten(args)
    shapes = [(tuple(x.shape), str(x.dtype), bool(getattr(x, "weak_type", False)))
              for x in leaves]
    return repr((str(tree), shapes))


def _key(identity: str, args: tuple[Any, ...], options: dict[str, Any] | None) -> str:
    from importlib.metadata import version

    import jax

    flags = [(name, str(getattr(jax.config, name, None))) for name in _FLAGS]
    text = repr((identity, _signature(args), sorted((options or {}).items()), source_digest(),
                 jax.__version__, version("jaxlib"), jax.default_backend(), flags))
    return hashlib.sha256(text.encode()).hexdigest()


def _serialisable() -> bool:
    """Whether ``jax.export`` can serialise here (it needs ``flatbuffers``)."""
    from importlib.util import find_spec

    return find_spec("flatbuffers") is not None


def compile_kept(jitted: Any, args: tuple[Any, ...], identity: str | None,
                 compiler_options: dict[str, Any] | None = None) -> Any:
    """``jitted.lower(*args).compile()``, with the lowering kept under ``identity`` between
    processes (see the module docstring); the result is called as the compiled program.
    ``compiler_options`` must be the ones ``jitted`` was made with (they apply to the kept
    lowering's compilation too)."""
    directory = lowerings_dir()
    if identity is None or directory is None or not _serialisable():
        return lower(jitted, args).compile()
    import jax
    from jax import export

    path = directory / (_key(identity, args, compiler_options) + _SUFFIX)
    exported = _read_kept(path)
    if exported is not None:
        try:
            return lower(jax.jit(exported.call, compiler_options=compiler_options),
                         args).compile()
        except Exception:  # a program that does not lower or compile: never kept again
            _drop(path)
    with _TRACING:
        exported = export.export(jitted)(*args)
    try:  # a cache: a folder that cannot be written only costs the next process a trace
        path.parent.mkdir(parents=True, exist_ok=True)
        payload = exported.serialize()
        write_atomic(path, _MAGIC + hashlib.sha256(payload).digest() + payload)
    except (OSError, ValueError):  # ValueError: a SpecError, the path is not a file
        pass
    return lower(jax.jit(exported.call, compiler_options=compiler_options), args).compile()


#: Held while a program is traced and lowered. The planner lowers two programs at once on
#: two threads (the optimiser here, the adversary on the spare core), and JAX's tracing of
#: the functions both programs share is not safe across threads: a cold fleet plan once
#: failed with JAX's StoreException ("Store occupied"). Tracing holds the GIL anyway, so
#: serialising it costs nothing; XLA's compile runs outside the lock, side by side.
_TRACING = threading.RLock()


def lower(jitted: Any, args: tuple[Any, ...]) -> Any:
    """``jitted.lower(*args)``, one trace at a time in the process."""
    with _TRACING:
        return jitted.lower(*args)


def _read_kept(path: Path) -> Any:
    """The kept program at ``path``, or None (no file, or a file that fails its checksum or
    cannot be deserialised: then it is deleted)."""
    from jax import export

    try:
        data = path.read_bytes()
    except OSError:  # missing, or unreadable: traced as if missing
        return None
    head = len(_MAGIC) + 32
    payload = data[head:]
    if data[:len(_MAGIC)] != _MAGIC or hashlib.sha256(payload).digest() != data[len(_MAGIC):head]:
        _drop(path)
        return None
    try:
        return export.deserialize(bytearray(payload))
    except Exception:  # checked but foreign (another JAX's format): trace again
        _drop(path)
        return None


def _drop(path: Path) -> None:
    """Delete a kept file that must not be used again (another process may have already)."""
    import contextlib

    with contextlib.suppress(OSError):
        path.unlink()


class KeptOnce:
    """``jit_once(fn, options)`` (a program run once or a few times, compiled at LLVM O0
    unless ``options`` say otherwise) whose lowering is kept under ``identity``; compiled on
    the first call with each argument signature."""

    def __init__(self, fn: Callable[..., Any], identity: str | None,
                 options: dict[str, Any] | None = None) -> None:
        from .jaxsetup import ONCE_OPTIONS, jit_once

        self._options = ONCE_OPTIONS if options is None else options
        self._jitted = jit_once(fn, self._options)
        self._identity = identity
        self._compiled: dict[str, Any] = {}

    def __call__(self, *args: Any) -> Any:
        signature = _signature(args)
        compiled = self._compiled.get(signature)
        if compiled is None:
            compiled = compile_kept(self._jitted, args, self._identity, self._options)
            self._compiled[signature] = compiled
        return compiled(*args)
