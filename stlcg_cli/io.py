"""Writing output files atomically, and JSON without NaN or Infinity."""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import tempfile
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from .errors import SpecError


def read_text_file(
    path: str | Path, what: str, *, encoding: str = "utf-8", source: str | None = None
) -> str:
    """The text of a user's input file; SpecError (exit 2) naming ``what`` if unreadable,
    not a regular file (a device, a FIFO), or larger than its limit (``limits.FILE_BYTES``),
    which is checked before anything is read."""
    import stat

    from .limits import FILE_BYTES

    path = Path(path)
    limit = FILE_BYTES.get(what, FILE_BYTES["mission file"])
    try:
        info = path.stat()
        if stat.S_ISDIR(info.st_mode):
            raise SpecError(f"{path} is a directory, not a {what}", source=source)
        if not stat.S_ISREG(info.st_mode):
            raise SpecError(f"{path} is not a regular file (a device or a pipe?); "
                            f"give a {what}", source=source)
        if info.st_size > limit:
            raise SpecError(f"{what} {path} has {info.st_size:,} bytes, above the limit of "
                            f"{limit:,}", source=source)
        with path.open("rb") as handle:
            data = handle.read(limit + 1)
        if len(data) > limit:  # grew while we looked
            raise SpecError(f"{what} {path} is larger than the limit of {limit:,} bytes",
                            source=source)
        # universal newlines, as Path.read_text does
        return data.decode(encoding).replace("\r\n", "\n").replace("\r", "\n")
    except FileNotFoundError:
        raise SpecError(f"no such {what}: {path}", source=source) from None
    except IsADirectoryError:
        raise SpecError(f"{path} is a directory, not a {what}", source=source) from None
    except UnicodeDecodeError as err:
        raise SpecError(f"cannot read {what} {path}: not {encoding} text ({err.reason} at "
                        f"byte {err.start})", source=source) from None
    except OSError as err:
        raise SpecError(f"cannot read {what} {path}: {err.strerror or err}",
                        source=source) from None


_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")


def safe_file_name(name: str, suffix: str, *, fallback: str = "mission") -> str:
    """A file name in the current folder derived from user text (a mission's name): path
    separators, '..' and anything but letters, digits, '.', '_' and '-' become '_'."""
    stem = _UNSAFE.sub("_", name).strip("._") or fallback
    return stem[:120] + suffix


def check_output(
    path: str | Path, what: str, *, inputs: Iterable[str | Path] = (), option: str = "--output"
) -> Path:
    """Refuse (SpecError, exit 2) an output target before any work is done: a folder, a
    missing or read-only parent folder, or a file that is one of the command's inputs."""
    path = Path(path)
    if path.is_dir():
        raise SpecError(f"{option} {path} is a folder; give a file name for the {what}")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise SpecError(f"{option} {path}: the folder {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise SpecError(f"{option} {path}: the folder {parent} is not writable")
    if path.exists() and not os.access(path, os.W_OK):
        raise SpecError(f"{option} {path}: the file is not writable")
    for source in inputs:
        if _same_file(path, Path(source)):
            raise SpecError(f"{option} {path} is also an input of this command; "
                            "an output never overwrites an input")
    return path


def _same_file(a: Path, b: Path) -> bool:
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
    except OSError:
        pass
    return a.resolve() == b.resolve()


def write_atomic(path: str | Path, data: str | bytes | bytearray) -> None:
    """Write text (UTF-8) or bytes to ``path`` via a temporary file in the same folder and a
    rename.

    A crash or Ctrl-C leaves either the old file or the new one, never half of one.
    """
    path = Path(path)
    directory = path.parent if str(path.parent) else Path(".")
    raw = data.encode("utf-8") if isinstance(data, str) else bytes(data)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(raw)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def finite_or_none(value: float) -> float | None:
    """A float for JSON, or None for NaN and +-inf."""
    value = float(value)
    return value if math.isfinite(value) else None


def jsonable(value: Any) -> Any:
    """Plain JSON data from nested dicts, lists, NumPy arrays and scalars; non-finite -> None."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return finite_or_none(float(value))
    if hasattr(value, "__array__"):
        return jsonable(np.asarray(value))
    return value


def dumps(value: Any) -> str:
    """JSON text; raises if anything non-finite slipped through."""
    return json.dumps(jsonable(value), indent=2, allow_nan=False) + "\n"
