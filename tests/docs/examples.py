"""The fenced examples of README.md, benchmarks/README.md and docs/, and how each is run.

Every fenced block is an example of one kind, decided by its language and title:

- ``console``: each ``$ command`` runs in the document's working folder and its output is
  compared with the lines below it (doctest's ``...`` matches anything; durations such as
  ``3.6 s`` are elided on both sides, since they are timings). ``stlplan`` runs in process
  (``| head``/``| tail``/``| grep`` applied afterwards); ``echo $?`` prints the last exit
  code; ``pip install -e DIR`` registers DIR's entry points as an installed distribution
  would, on ``sys.path`` and for this document only; anything else runs in ``bash``.
- ``python``: run in the document's namespace; a block that starts with ``>>>`` is a doctest
  (outputs compared, ``...`` allowed).
- a block with ``title="PATH"``: written to PATH in the working folder (later examples use
  it); YAML, JSON and TOML must parse and Python must compile.
- ``bash``: commands too slow or too global to run here (installs, benchmarks, the test
  suite); each is checked without running it: ``stlplan`` commands and options exist,
  scripts and test paths exist, ``pip`` extras exist.
- ``yaml`` / ``json`` / ``toml`` without a title must parse; a YAML block after
  ``<!-- example: merge-into=FILE -->`` must give a valid mission merged into FILE; a GitHub
  workflow's ``run:`` lines are checked like ``bash``.
- ``stl``: each line must parse as a formula (regions, groups and agents from the mission named by
  ``<!-- example: mission=FILE -->``).
- ``lark``: the grammar, included from ``grammars/stl.lark``.
- ``text`` and ``bibtex``: shown, not run.

A block whose only line is ``--8<-- "PATH"`` (a snippet include) stands for PATH's text.
Each document runs in its own temporary folder in which ``specs``, ``benchmarks``,
``examples`` and ``grammars`` are links to the repository's.
"""

from __future__ import annotations

import contextlib
import doctest
import hashlib
import importlib
import importlib.util
import json
import os
import re
import shlex
import subprocess
import sys
import traceback
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import tomllib
import yaml

ROOT = Path(__file__).resolve().parents[2]
DOCUMENTS = [ROOT / "README.md", ROOT / "benchmarks" / "README.md",
             *sorted((ROOT / "docs").rglob("*.md"))]
LINKED = ("specs", "benchmarks", "examples", "grammars")

RUN = "run"  # console and python: executed, outputs compared
FILE = "file"  # a titled block: written to the working folder
STATIC = "static"  # checked without running (bash, yaml, json, toml, stl, lark)
SHOWN = "shown"  # text, bibtex
KINDS = {"console": RUN, "python": RUN, "bash": STATIC, "yaml": STATIC, "json": STATIC,
         "toml": STATIC, "stl": STATIC, "lark": STATIC, "text": SHOWN, "bibtex": SHOWN}
FILE_LANGUAGES = {"yaml", "json", "toml", "csv", "python", "stl", "text"}

FENCE = re.compile(r"^(?P<indent>[ \t]*)(?P<fence>`{3,}|~{3,})(?P<info>.*)$")
DIRECTIVE = re.compile(r"^\s*<!--\s*example:\s*(?P<args>.*?)\s*-->\s*$")
SNIPPET = re.compile(r'^\s*--8<--\s+"(?P<path>[^"]+)"\s*$')
TITLE = re.compile(r'title="(?P<title>[^"]*)"')
# a duration, not a time along a trace (those read "t = 0.1 s"): elided in console output
DURATION = re.compile(r"(?<![=\d.] )(?<!=)\b\d+\.\d+ s\b")


@dataclass(frozen=True)
class Block:
    """One fenced block of a Markdown document."""

    path: Path
    line: int  # of the opening fence, 1-based
    language: str
    title: str | None
    directives: dict[str, str]
    text: str
    include: str | None  # the snippet's path when the block is one include line

    @property
    def id(self) -> str:
        return f"{self.path.relative_to(ROOT).as_posix()}:{self.line}"

    @property
    def kind(self) -> str | None:
        if self.title is not None:
            return FILE if self.language in FILE_LANGUAGES else None
        return KINDS.get(self.language)


def parse(path: Path) -> list[Block]:
    """Every fenced block of ``path``, in order."""
    lines = path.read_text(encoding="utf-8").splitlines()
    blocks: list[Block] = []
    directives: dict[str, str] = {}
    i = 0
    while i < len(lines):
        line = lines[i]
        found = DIRECTIVE.match(line)
        if found:
            directives = dict(arg.split("=", 1) for arg in found["args"].split())
            i += 1
            continue
        opening = FENCE.match(line)
        if not opening:
            if line.strip():
                directives = {}
            i += 1
            continue
        indent, fence, info = opening["indent"], opening["fence"], opening["info"].strip()
        start = i + 1
        body: list[str] = []
        i += 1
        while i < len(lines):
            closing = FENCE.match(lines[i])
            if (closing and closing["fence"][0] == fence[0]
                    and len(closing["fence"]) >= len(fence) and not closing["info"].strip()):
                break
            body.append(lines[i][len(indent):] if lines[i].startswith(indent) else lines[i])
            i += 1
        i += 1
        language = info.split()[0] if info else ""
        title = TITLE.search(info)
        text = "\n".join(body) + ("\n" if body else "")
        include = None
        if len(body) == 1 and (snippet := SNIPPET.match(body[0])):
            include = snippet["path"]
            text = (ROOT / include).read_text(encoding="utf-8")
        blocks.append(Block(path, start, language, title["title"] if title else None,
                            directives, text, include))
        directives = {}
    return blocks


def all_blocks() -> list[Block]:
    return [b for path in DOCUMENTS for b in parse(path)]


def fence_lines(path: Path) -> int:
    """How many lines of ``path`` open or close a fence (an independent count)."""
    return sum(1 for line in path.read_text(encoding="utf-8").splitlines()
               if re.match(r"^\s*(```|~~~)", line))


# ---------------------------------------------------------------------------- comparison

_CHECKER = doctest.OutputChecker()


def normalise(text: str) -> str:
    lines = [DURATION.sub("<duration>", line.rstrip()) for line in text.splitlines()]
    while lines and not lines[-1]:
        lines.pop()
    return "\n".join(lines) + "\n"  # "...\n" also matches no output at all


def matches(expected: str, got: str) -> bool:
    return _CHECKER.check_output(normalise(expected), normalise(got), doctest.ELLIPSIS)


# ---------------------------------------------------------------------------- the runner

#: (argv, env, folder snapshot) -> (exit code, output, files written): an stlplan command
#: run twice on the same inputs (the README's plan and a how-to's) runs once per session.
_MEMO: dict[tuple[Any, ...], tuple[int, str, dict[str, bytes]]] = {}


def _snapshot(folder: Path) -> dict[str, str]:
    out = {}
    for base, dirs, files in os.walk(folder):
        dirs[:] = [d for d in dirs if not (Path(base) / d).is_symlink()]
        for name in files:
            path = Path(base) / name
            if not path.is_symlink():
                out[path.relative_to(folder).as_posix()] = hashlib.sha256(
                    path.read_bytes()).hexdigest()
    return out


@contextlib.contextmanager
def _inside(folder: Path) -> Iterator[None]:
    old = Path.cwd()
    os.chdir(folder)
    try:
        yield
    finally:
        os.chdir(old)


def _filter(output: str, words: list[str]) -> str | None:
    """``output`` through ``head``/``tail``/``grep`` as ``words`` ask, or None if unknown."""
    lines = output.splitlines(keepends=True)
    if words[0] in ("head", "tail"):
        count = 10
        rest = words[1:]
        if rest[:1] == ["-n"] and len(rest) == 2:
            count = int(rest[1])
        elif len(rest) == 1 and re.fullmatch(r"-\d+", rest[0]):
            count = int(rest[0][1:])
        elif rest:
            return None
        return "".join(lines[:count] if words[0] == "head" else lines[-count:])
    if words[0] == "grep" and len(words) == 2:
        return "".join(line for line in lines if re.search(words[1], line))
    return None


@dataclass
class DocumentRun:
    """One document's examples, run in order in one folder and one Python namespace."""

    path: Path
    blocks: list[Block]
    work: Path
    namespace: dict[str, Any] = field(default_factory=lambda: {"__name__": "__docs__"})
    last_code: int = 0
    done: int = 0
    failed: str | None = None
    added_paths: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.work.mkdir(parents=True)
        for name in LINKED:
            (self.work / name).symlink_to(ROOT / name, target_is_directory=True)

    # ------------------------------------------------------------------ driving

    def run_through(self, block: Block) -> None:
        index = self.blocks.index(block)
        while self.done <= index:
            current = self.blocks[self.done]
            if self.failed is not None:
                raise AssertionError(f"an earlier example of this document failed: {self.failed}")
            try:
                self.run(current)
            except BaseException:
                self.failed = current.id
                raise
            finally:
                self.done += 1

    def run(self, block: Block) -> None:
        kind = block.kind
        if kind == FILE:
            self.write_file(block)
        elif block.language == "console":
            self.run_console(block)
        elif block.language == "python":
            self.run_python(block)
        elif kind == STATIC:
            check_static(block, self.work)
        elif kind != SHOWN:
            raise AssertionError(f"{block.id}: a ```{block.language} block is no known kind "
                                 f"of example ({', '.join(sorted(KINDS))}, or a title=)")

    def close(self) -> None:
        """Undo what simulated installs added to ``sys.path`` and ``sys.modules``."""
        for entry in self.added_paths:
            while entry in sys.path:
                sys.path.remove(entry)
            for name, module in list(sys.modules.items()):
                if (getattr(module, "__file__", None) or "").startswith(entry):
                    del sys.modules[name]
        self.added_paths.clear()
        importlib.invalidate_caches()

    # ------------------------------------------------------------------ kinds

    def write_file(self, block: Block) -> None:
        assert block.title
        target = self.work / block.title
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(block.text, encoding="utf-8")
        check_parses(block)

    def run_python(self, block: Block) -> None:
        with _inside(self.work):
            if block.text.lstrip().startswith(">>>"):
                test = doctest.DocTestParser().get_doctest(
                    block.text, self.namespace, block.id, str(block.path), block.line)
                report: list[str] = []
                runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
                runner.run(test, out=report.append, clear_globs=False)
                self.namespace.update(test.globs)  # DocTest ran on a copy
                assert not runner.failures, "".join(report)
            else:
                exec(compile(block.text, block.id, "exec"), self.namespace)

    def run_console(self, block: Block) -> None:
        for command, expected in console_steps(block.text):
            code, output = self.run_command(command)
            self.last_code = code
            assert matches(expected, output), (
                f"{block.id}: $ {command}\n(exit {code})\n--- expected\n{expected}"
                f"--- got\n{output}")

    def run_command(self, command: str) -> tuple[int, str]:
        if command.strip() == "echo $?":
            return 0, f"{self.last_code}\n"
        lexer = shlex.shlex(command, posix=True, punctuation_chars=True)
        lexer.whitespace_split = True
        try:
            words = list(lexer)
        except ValueError:
            return self.run_bash(command)
        if any(w in (">", ">>", "<", ";", "&&", "||", "&") for w in words):
            return self.run_bash(command)
        stages: list[list[str]] = [[]]
        for word in words:
            if word == "|":
                stages.append([])
            else:
                stages[-1].append(word)
        first = stages[0]
        env = {}
        while first and re.fullmatch(r"[A-Z_][A-Z0-9_]*=.*", first[0]):
            key, _, value = first.pop(0).partition("=")
            env[key] = value
        if first[:1] == ["pip"] and first[1:3] == ["install", "-e"] and len(stages) == 1:
            return self.install(first[3])
        if first[:1] != ["stlplan"]:
            return self.run_bash(command)
        code, output = self.stlplan(first[1:], env)
        for stage in stages[1:]:
            filtered = _filter(output, stage)
            if filtered is None:
                return self.run_bash(command)
            output, code = filtered, 0
        return code, output

    def stlplan(self, args: list[str], env: dict[str, str]) -> tuple[int, str]:
        from typer.testing import CliRunner

        from stlcg_cli.cli.app import app

        expanded: list[str] = []
        for arg in args:
            if any(c in arg for c in "*?") and not arg.startswith(("'", '"')):
                hits = sorted(p.relative_to(self.work).as_posix()
                              for p in self.work.glob(arg))
                expanded.extend(hits or [arg])
            else:
                expanded.append(arg)
        key = (tuple(expanded), tuple(sorted(env.items())),
               tuple(sorted(_snapshot(self.work).items())))
        if key in _MEMO:
            code, output, files = _MEMO[key]
            for name, data in files.items():
                (self.work / name).parent.mkdir(parents=True, exist_ok=True)
                (self.work / name).write_bytes(data)
            return code, output
        before = _snapshot(self.work)
        with _inside(self.work):
            result = CliRunner().invoke(app, expanded, env=env or None)
        if result.exception is not None and not isinstance(result.exception, SystemExit):
            raise AssertionError("stlplan raised:\n" + "".join(
                traceback.format_exception(result.exception)))
        after = _snapshot(self.work)
        files = {name: (self.work / name).read_bytes()
                 for name, digest in after.items() if before.get(name) != digest}
        _MEMO[key] = (result.exit_code, result.output, files)
        return result.exit_code, result.output

    def run_bash(self, command: str) -> tuple[int, str]:
        env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}"
                   f"{os.environ.get('PATH', '')}")
        proc = subprocess.run(["bash", "-c", command], cwd=self.work, env=env, text=True,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=120)
        return proc.returncode, proc.stdout

    def install(self, folder: str) -> tuple[int, str]:
        """``pip install -e folder``, as far as stlplan can tell: the project's importable
        folder on ``sys.path`` and its entry points in a ``.dist-info`` beside it."""
        project = (self.work / folder).resolve()
        meta = tomllib.loads((project / "pyproject.toml").read_text(encoding="utf-8"))["project"]
        site = self.work / ".site"
        info = site / f"{meta['name'].replace('-', '_')}-{meta['version']}.dist-info"
        info.mkdir(parents=True)
        (info / "METADATA").write_text(
            f"Metadata-Version: 2.1\nName: {meta['name']}\nVersion: {meta['version']}\n")
        groups = meta.get("entry-points", {})
        (info / "entry_points.txt").write_text("".join(
            f"[{group}]\n" + "".join(f"{k} = {v}\n" for k, v in points.items())
            for group, points in groups.items()))
        for entry in (str(project), str(site)):
            sys.path.insert(0, entry)
            self.added_paths.append(entry)
        importlib.invalidate_caches()
        return 0, ""


def console_steps(text: str) -> list[tuple[str, str]]:
    """(command, expected output) pairs of a console block."""
    steps: list[tuple[str, str]] = []
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        line = lines[i]
        assert line.startswith("$ "), f"console output before any command: {line!r}"
        command = line[2:]
        while command.endswith("\\") and i + 1 < len(lines):
            i += 1
            command = command[:-1] + " " + lines[i].strip()
        i += 1
        output: list[str] = []
        while i < len(lines) and not lines[i].startswith("$ "):
            output.append(lines[i])
            i += 1
        steps.append((command, "\n".join(output) + ("\n" if output else "")))
    return steps


# ------------------------------------------------------------------------ static checks


def check_parses(block: Block) -> None:
    """A file's or data block's text parses as its language says."""
    if block.language == "yaml":
        list(yaml.safe_load_all(block.text))
    elif block.language == "json":
        json.loads(block.text)
    elif block.language == "toml":
        tomllib.loads(block.text)
    elif block.language == "python":
        compile(block.text, block.id, "exec")


def _deep_merge(base: Any, extra: Any) -> Any:
    if isinstance(base, dict) and isinstance(extra, dict):
        merged = dict(base)
        for key, value in extra.items():
            merged[key] = _deep_merge(base[key], value) if key in base else value
        return merged
    return extra


def check_static(block: Block, work: Path) -> None:
    if block.language in ("yaml", "json", "toml"):
        check_parses(block)
    if block.language == "yaml":
        data = yaml.safe_load(block.text)
        if "merge-into" in block.directives:
            import stlcg_cli

            base = yaml.safe_load((ROOT / block.directives["merge-into"]).read_text())
            stlcg_cli.parse_mission(yaml.safe_dump(_deep_merge(base, data)), source=block.id)
        if isinstance(data, dict) and "jobs" in data:
            for job in data["jobs"].values():
                for step in job.get("steps", []):
                    if "run" in step:
                        check_commands(step["run"], block.id)
    elif block.language == "bash":
        check_commands(block.text, block.id)
    elif block.language == "stl":
        import stlcg_cli

        regions: dict[str, object] = {}
        groups: dict[str, object] = {}
        agents: Any = None
        if "mission" in block.directives:
            mission = stlcg_cli.load_mission(work / block.directives["mission"])
            regions, groups = dict(mission.regions), dict(mission.groups)
            agents = mission.agents or None  # a fleet's agents: r1.px, dist(a, b), ...
        for number, line in enumerate(block.text.splitlines(), block.line + 1):
            if line.split("#", 1)[0].strip():
                try:
                    stlcg_cli.parse_formula(line, regions=regions, groups=groups,
                                            agents=agents)
                except stlcg_cli.SpecError as err:
                    raise AssertionError(f"{block.path}:{number}: {err}") from None
    elif block.language == "lark":
        assert block.include == "grammars/stl.lark", f"{block.id}: include the grammar file"


def _hook(name: str) -> Any:
    """A module of docs/_hooks/, imported once (as mkdocs would, by its path)."""
    key = f"docs_hooks_{name}"
    if key not in sys.modules:
        spec = importlib.util.spec_from_file_location(key, ROOT / "docs" / "_hooks" / f"{name}.py")
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[key] = module
        spec.loader.exec_module(module)
    return sys.modules[key]


def cli_reference() -> Any:
    """The docs hook that renders the command-line reference (docs/_hooks/cli_reference.py)."""
    return _hook("cli_reference")


def figures() -> Any:
    """The docs hook that draws the site's figures (docs/_hooks/figures.py)."""
    return _hook("figures")


ALLOWED_TOOLS = {"cd", "git", "mkdir", "ruff", "mkdocs", "pre-commit", "source", ".", "cp"}


def check_commands(script: str, where: str) -> None:
    """Each command of a shell script exists as written (nothing is run)."""
    joined = re.sub(r"\\\n\s*", " ", script)
    for line in joined.splitlines():
        lexer = shlex.shlex(line, posix=True, punctuation_chars=";&|")
        lexer.whitespace_split = True
        lexer.commenters = "#"
        words = list(lexer)
        command: list[str] = []
        for word in [*words, ";"]:
            if word in (";", "&&", "||", "|", "&"):
                if command:
                    check_command(command, f"{where}: {line.strip()}")
                command = []
            else:
                command.append(word)


def check_command(words: list[str], where: str) -> None:
    while words and re.fullmatch(r"[A-Z_][A-Z0-9_]*=.*", words[0]):
        words = words[1:]
    tool, args = words[0], words[1:]
    if tool == "stlplan":
        reference = cli_reference()
        name = args[0]
        assert name in reference.command_names(), f"{where}: no command stlplan {name}"
        known = reference.option_names(name)
        for arg in args[1:]:
            option = arg.split("=", 1)[0]
            if option.startswith("-") and not re.fullmatch(r"-\d.*", option):
                assert option in known, f"{where}: stlplan {name} has no option {option}"
    elif tool in ("python", "python3"):
        if args[:1] == ["-m"]:
            module = args[1]
            if module != "venv":
                assert importlib.util.find_spec(module) is not None, f"{where}: no {module}"
        elif args and args[0].endswith(".py"):
            assert (ROOT / args[0]).is_file(), f"{where}: no script {args[0]}"
    elif tool == "pip":
        extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
            "optional-dependencies"]
        for arg in args:
            for group in re.findall(r"\[([^\]]+)\]", arg):
                for extra in group.split(","):
                    assert extra.strip() in extras, f"{where}: no extra [{extra}]"
    elif tool == "pytest":
        for arg in args:
            if "/" in arg and not arg.startswith("-"):
                assert (ROOT / arg.split("::")[0]).exists(), f"{where}: no {arg}"
    elif tool == "dask":
        assert (Path(sys.executable).parent / "dask").exists(), f"{where}: no dask command"
        assert args[0] in ("scheduler", "worker"), where
    else:
        assert tool in ALLOWED_TOOLS, f"{where}: unknown command {tool} (run it, or allow it)"
