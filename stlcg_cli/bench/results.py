"""A bench output folder: its lock, its rows (checked before any trial runs), appends that
stay inside it, and the file names of its plans.

Everything here treats the folder's contents as input: ``results.jsonl`` is read within a
size limit and never through a symbolic link, every row is checked before it is used (a row
another program wrote fails up front, not after an hour of trials), and rows are keyed by
(mission id, method, seed), so a row that is already there is never added again.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import stat
from pathlib import Path
from typing import Any

from ..errors import SpecError

RESULTS = "results.jsonl"
PLANS = "plans"

#: A row's key: (mission id, method, seed). Rows written before mission ids existed use
#: ("name:" + mission name, method, seed).
RowKey = tuple[str, str, int]

_SLUG = re.compile(r"[^A-Za-z0-9_-]+")
#: Columns that must hold a number (summary.md and plot read them as numbers).
_NUMBERS = ("judge_rho", "wall_s")
#: Columns that may be absent or null, else of the given types.
_OPTIONAL: dict[str, tuple[type, ...]] = {
    "compile_s": (int, float), "examples": (int, float),
    "mission_id": (str,), "mission_sha256": (str,), "settings": (dict,),
    "mip_status": (str,), "mip_rho": (int, float), "certified": (str,),
    "certify_time_limit": (int, float), "internal_rho": (int, float),
    "smooth_rho": (int, float), "judge_margin": (int, float),
}


def mission_id(name: str, path: str | Path, out_dir: str | Path) -> str:
    """The id of a mission file in a bench folder: a slug of its name (letters, digits, '_'
    and '-' only) and a short hash of where the file lies as seen from the folder, so that
    two missions with one name get two ids, and the same file keeps its id when the folder
    and the file move together."""
    slug = _SLUG.sub("_", name).strip("_-")[:40] or "mission"
    where = os.path.relpath(Path(path).resolve(), Path(out_dir).resolve())
    return f"{slug}-{hashlib.sha256(where.encode('utf-8', 'surrogatepass')).hexdigest()[:10]}"


def plan_file_name(mission: str, method: str, seed: int) -> str:
    """The plan file of a trial, inside ``plans/`` (``mission`` is a :func:`mission_id`)."""
    return f"{_SLUG.sub('_', mission)}-{_SLUG.sub('_', method)}-{int(seed)}.json"


def mission_key(row: dict[str, Any]) -> str:
    """Which mission a row is of: its mission id, or for older rows ``name:`` + its name."""
    return str(row.get("mission_id") or "name:" + str(row["mission"]))


def row_key(row: dict[str, Any]) -> RowKey:
    """A checked row's key (see :data:`RowKey`)."""
    return mission_key(row), str(row["method"]), int(row["seed"])


def row_problem(row: object) -> str | None:
    """What makes ``row`` unusable as a bench row, or None."""
    from ..limits import SEED_MAX

    if not isinstance(row, dict):
        return f"a row is a JSON object, got {_shown(row)}"
    for name in ("mission", "method"):
        if not isinstance(row.get(name), str) or not row[name]:
            return f"{name} must be a non-empty string, got {_shown(row.get(name))}"
    seed = row.get("seed")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= SEED_MAX:
        return f"seed must be an integer in 0..{SEED_MAX}, got {_shown(seed)}"
    if not isinstance(row.get("success"), bool):
        return f"success must be true or false, got {_shown(row.get('success'))}"
    for name in _NUMBERS:
        value = row.get(name)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return f"{name} must be a number, got {_shown(value)}"
    for name, types in _OPTIONAL.items():
        value = row.get(name)
        if value is not None and (isinstance(value, bool) or not isinstance(value, types)):
            return f"{name} must be {' or '.join(t.__name__ for t in types)} or null, got " \
                   f"{_shown(value)}"
    for name in (*_NUMBERS, *_OPTIONAL):
        value = row.get(name)
        if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 2**63:
            return f"{name} is too large to be a measurement, got {_shown(value)}"
    return None


def _shown(value: object) -> str:
    if value is None:
        return "nothing"
    try:
        text = json.dumps(value)
    except (TypeError, ValueError):
        text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def read_results(path: Path) -> tuple[list[dict[str, Any]], bool]:
    """The rows of a results file, and whether it needs rewriting.

    A line that is not JSON is a write torn by a crash: dropped (and the file needs
    rewriting). A line that is JSON but not a row (foreign data, a seed of "x" or 1e400, a
    row without wall_s) is a SpecError naming the line. A row whose key an earlier row
    already has (two benches that appended at once, before folders were locked) is dropped
    too. The file is read within ``limits.FILE_BYTES`` and never through a symbolic link.
    """
    from ..io import read_text_file

    try:
        path.lstat()
    except FileNotFoundError:
        return [], False
    except OSError as err:
        raise SpecError(f"cannot read {path}: {err.strerror or err}") from None
    text = read_text_file(path, "results file", follow_links=False)
    rows: list[dict[str, Any]] = []
    seen: set[RowKey] = set()
    rewrite = False
    for number, line in enumerate(text.split("\n"), 1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            rewrite = True
            continue
        except RecursionError:
            raise SpecError(f"{path}:{number}: the row nests too deeply to read") from None
        problem = row_problem(row)
        if problem is not None:
            raise SpecError(f"{path}:{number}: not a bench row: {problem}; move the file "
                            "away or use another --output folder")
        key = row_key(row)
        if key in seen:
            rewrite = True
            continue
        seen.add(key)
        rows.append(row)
    return rows, rewrite


class BenchFolder:
    """A bench output folder held by one run: ``with BenchFolder(path) as folder: ...``.

    On entry the folder is checked (a folder that can be written, whose ``plans/`` is a
    real folder and whose ``results.jsonl`` is no link), created, and locked (``flock``),
    so that a second bench on the same folder is refused (SpecError) instead of running the
    same trials and appending the same rows. Rows are appended one whole line at a time,
    never through a link.
    """

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.results = self.path / RESULTS
        self.plans = self.path / PLANS
        self._lock: int | None = None

    def __enter__(self) -> BenchFolder:
        from ..io import check_output_folder

        check_output_folder(self.path, "bench results")
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise SpecError(f"--output {self.path}: cannot make the folder: "
                            f"{err.strerror or err}") from None
        self._lock = _lock(self.path)
        try:
            self._check_contents()
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def make_plans(self) -> None:
        """Create ``plans/`` (once the run is known to go ahead: a refused run adds nothing)."""
        with contextlib.suppress(FileExistsError):
            self.plans.mkdir()

    def __exit__(self, *exc: object) -> None:
        if self._lock is not None:
            os.close(self._lock)  # closing the descriptor releases the lock
            self._lock = None

    def _check_contents(self) -> None:
        for path, kind in ((self.results, "file"), (self.plans, "folder")):
            try:
                mode = path.lstat().st_mode
            except FileNotFoundError:
                continue
            wanted = stat.S_ISDIR(mode) if kind == "folder" else stat.S_ISREG(mode)
            if not wanted:
                what = "a symbolic link" if stat.S_ISLNK(mode) else f"not a {kind}"
                raise SpecError(f"{path} is {what}; a bench folder keeps its results and "
                                "plans inside it (move it away or use another --output)")

    def append(self, row: dict[str, Any]) -> None:
        """Add one row as one line at the end of the results file."""
        flags = os.O_WRONLY | os.O_APPEND | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0)
        try:
            fd = os.open(self.results, flags, 0o644)
        except OSError as err:
            raise SpecError(f"cannot append to {self.results}: {err.strerror or err}") from None
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            if not stat.S_ISREG(os.fstat(handle.fileno()).st_mode):
                raise SpecError(f"{self.results} is not a regular file")
            handle.write(json.dumps(row) + "\n")
            handle.flush()


def _lock(folder: Path) -> int | None:
    """An exclusive lock on ``folder`` (its descriptor; closing it unlocks), or SpecError when
    another process holds one. None where the system has no flock (the rows' keys still keep
    a resume from adding a row twice)."""
    try:
        import fcntl
    except ImportError:  # not a POSIX system
        return None
    fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise SpecError(f"another stlplan bench is writing to {folder}; wait for it to end "
                        "or give this one another --output folder") from None
    except OSError:  # a file system without locks
        return fd
    return fd
