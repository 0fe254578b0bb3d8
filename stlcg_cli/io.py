"""Reading input files within limits, writing output files atomically, and JSON without NaN
or Infinity."""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import stat
import tempfile
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .errors import SpecError


def read_text_file(
    path: str | Path, what: str, *, encoding: str = "utf-8", source: str | None = None,
    follow_links: bool = True,
) -> str:
    """The text of a user's input file; SpecError (exit 2) naming ``what`` if unreadable,
    not a regular file (a device, a FIFO), or larger than its limit (``limits.FILE_BYTES``),
    which is checked before anything is read. ``follow_links=False`` refuses a symbolic
    link too (a file that must lie in its folder)."""
    from .limits import FILE_BYTES

    path = Path(path)
    limit = FILE_BYTES.get(what, FILE_BYTES["mission file"])
    try:
        info = path.stat() if follow_links else path.lstat()
        if stat.S_ISLNK(info.st_mode):
            raise SpecError(f"{path} is a symbolic link; the {what} must be a file in its "
                            "folder", source=source)
        if stat.S_ISDIR(info.st_mode):
            raise SpecError(f"{path} is a directory, not a {what}", source=source)
        if not stat.S_ISREG(info.st_mode):
            raise SpecError(f"{path} is not a regular file (a device or a pipe?); "
                            f"give a {what}", source=source)
        if info.st_size > limit:
            raise SpecError(f"{what} {path} has {info.st_size:,} bytes, above the limit of "
                            f"{limit:,}", source=source)
        # no waiting for a writer if a FIFO was put there after the check above
        flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0)
        flags |= 0 if follow_links else getattr(os, "O_NOFOLLOW", 0)
        with os.fdopen(os.open(path, flags), "rb") as handle:
            if not stat.S_ISREG(os.fstat(handle.fileno()).st_mode):  # swapped while we looked
                raise SpecError(f"{path} is not a regular file; give a {what}", source=source)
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
    path: str | Path, what: str, *, inputs: Iterable[str | Path] = (), option: str = "--output",
    others: Mapping[str, str | Path | None] | None = None,
) -> Path:
    """Refuse (SpecError, exit 2) an output target before any work is done: a folder, a
    device, FIFO or socket (an output is always a regular file, replaced whole), a missing
    or read-only parent folder, a file that is one of the command's inputs, or the same file
    as another output of the command (``others``: option -> path)."""
    path = Path(path)
    if path.is_dir():
        raise SpecError(f"{option} {path} is a folder; give a file name for the {what}")
    _refuse_special(path, option, what)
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
    for other_option, other in (others or {}).items():
        if other is not None and other_option != option and _same_file(path, Path(other)):
            raise SpecError(f"{option} {path} and {other_option} {other} are the same file; "
                            "each output of a command needs a file of its own")
    return path


def check_output_folder(path: str | Path, what: str, *, option: str = "--output") -> Path:
    """Refuse (SpecError, exit 2) an output folder before any work is done: a file, a
    folder that cannot be written, or a path whose nearest existing parent is a file or
    cannot be written (the folder is created later)."""
    path = Path(path)
    probe = path
    while not probe.exists() and not probe.is_symlink():
        if probe.parent == probe:
            break
        probe = probe.parent
    if probe != path and not probe.is_dir():
        raise SpecError(f"{option} {path}: {probe} is a file, not a folder; give a folder for "
                        f"the {what}")
    if probe == path and not path.is_dir():
        raise SpecError(f"{option} {path} is a file; give a folder for the {what}")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise SpecError(f"{option} {path}: the folder {probe} is not writable")
    return path


def _refuse_special(path: Path, option: str, what: str) -> None:
    """SpecError if ``path`` (its link followed) exists and is not a regular file."""
    try:
        mode = path.stat().st_mode
    except OSError:  # missing, or a dangling link: a new file will be made
        return
    if not stat.S_ISREG(mode) and not stat.S_ISDIR(mode):
        raise SpecError(f"{option} {path} is not a regular file (a device, a FIFO or a "
                        f"socket); give a file name for the {what}")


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

    A crash or Ctrl-C leaves either the old file or the new one, never half of one. A target
    that is not a regular file (a device such as /dev/null, a FIFO, a socket, a folder) is
    never renamed over: SpecError (exit 2), the node untouched. Characters UTF-8 cannot
    hold (lone surrogates) are written as backslash escapes.
    """
    path = Path(path)
    directory = path.parent if str(path.parent) else Path(".")
    raw = (data.encode("utf-8", errors="backslashreplace") if isinstance(data, str)
           else bytes(data))
    _refuse_special_target(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(raw)
            handle.flush()
            os.fsync(handle.fileno())
        _refuse_special_target(path)  # made while we wrote
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def _refuse_special_target(path: Path) -> None:
    """SpecError unless ``path`` is missing, a regular file or a symbolic link (the rename
    replaces the link itself, never what it points to)."""
    try:
        mode = path.lstat().st_mode
    except FileNotFoundError:
        return
    if stat.S_ISDIR(mode):
        raise SpecError(f"{path} is a folder; an output file cannot replace it")
    if not (stat.S_ISREG(mode) or stat.S_ISLNK(mode)):
        raise SpecError(f"{path} is not a regular file (a device, a FIFO or a socket); "
                        "an output file never replaces one")


def parse_json(text: str, source: str | Path, what: str, **options: Any) -> Any:
    """JSON text to data; SpecError (exit 2) naming ``source`` for malformed JSON, and for
    nesting too deep to read (a 100,000-deep ``[[[...]]]``), which is refused rather than a
    RecursionError. ``options`` go to :func:`json.loads`."""
    try:
        return json.loads(text, **options)
    except json.JSONDecodeError as err:
        raise SpecError(f"{source}:{err.lineno}:{err.colno}: not a valid {what} (bad or "
                        f"truncated JSON: {err.msg})") from None
    except RecursionError:
        raise SpecError(f"{source}: the {what} nests arrays or objects too deeply to read "
                        "(hundreds of levels); no stlplan file nests more than a few") from None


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
