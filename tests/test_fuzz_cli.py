"""Fuzzing the command line: random options, mutated missions, specs, CSVs and plan files.

The contract every run must keep, whatever the input:

* the exit code is 0, 1, 2, 3 or 4;
* exit 2 says where: a ``file:line[:column]``, an option (``--dt``) or the input file's name;
* exit 3 is a stated numerical failure, never an unexpected exception (the generic
  "set STLPLAN_DEBUG=1 for a traceback" path means a bug);
* no traceback is printed;
* nothing is written except the output file the command line names, inside the run's folder;
* no run raises the process's peak memory by :data:`PEAK_RSS` or more.

Hostile files, strings and environments (issue 23) keep it too: outputs that are FIFOs,
devices, folders or links to devices are refused and left alone; no user text (a name, a
key, a path, a spec line, with any line break) makes a line that reads as a GitHub workflow
command; quantifier, alias and nesting bombs are refused before the work; a damaged kept
lowering is never a failure; benches started together on one folder never duplicate a row;
any name prints on any terminal encoding and fits in JUnit XML; and a real process with a
standard stream closed, full or broken exits within the contract, stdout pure JSON.

Runs are in-process (Typer's CliRunner). For the commands that plan, simulate or certify,
the expensive library call is replaced by a stub that stops the run once every input check
has passed: those checks are what is fuzzed, cheaply. Examples are derandomised, so a
failure reproduces.
"""

from __future__ import annotations

import inspect
import json
import os
import re
import resource
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from stlcg_cli.cli.app import app

ROOT = Path(__file__).resolve().parents[1]
MISSIONS = sorted(p for p in ROOT.glob("specs/**/*.yaml"))
MISSION_TEXTS = [p.read_text(encoding="utf-8") for p in MISSIONS]
#: Peak resident memory of the test process (JAX included) allowed during the fuzz.
PEAK_RSS = 4 * 2**30

#: STLPLAN_FUZZ_SCALE=N: N times the examples, freshly random (a soak); 1: derandomised.
SCALE = int(os.environ.get("STLPLAN_FUZZ_SCALE", "1"))
FUZZ = settings(derandomize=SCALE == 1, deadline=None, database=None,
                suppress_health_check=list(HealthCheck))

#: Values that go wrong in many ways: huge, tiny, negative, not numbers, not finite.
NASTY = ["0", "-1", "1", "-0", "1e308", "1e999", "-1e999", "1e-320", "nan", "NaN", "inf",
         "-inf", ".inf", ".nan", "abc", "", " ", "1_000", "0x10", "2**10", "9" * 400,
         "1.5", "-2.5", "true", "null", "[]", "{}", "[1, 2]", "'x'", '"', "é", "\t",
         "1e6", "1000001", "4097", "100000000000", "-9223372036854775809",
         "9223372036854775808"]

LOCATED = re.compile(r"\S+:\d+(:\d+)?:|--[a-z][a-z-]*|'[A-Z_]+'|\b[A-Z_]{3,}\b")


class _Reached(BaseException):
    """Raised by the stubs: every input check passed and the real work would start."""


def _stub(*args, **kwargs):
    raise _Reached()


@pytest.fixture(autouse=True)
def _cheap(monkeypatch, tmp_path_factory):
    monkeypatch.setenv("STLPLAN_NO_CACHE", "1")
    monkeypatch.setenv("STLPLAN_CACHE_DIR", str(tmp_path_factory.mktemp("jax-cache")))
    monkeypatch.delenv("STLPLAN_DEBUG", raising=False)
    import importlib

    # every place the expensive calls are looked up from (module attributes at call time)
    for module, name in [("stlcg_cli.problem._problem", "make_problem"),
                         ("stlcg_cli.judging._verify", "make_problem"),
                         ("stlcg_cli.planning", "plan"),
                         ("stlcg_cli.mission.simulate", "simulate"),
                         ("stlcg_cli.certify", "certify_plan"),
                         ("stlcg_cli.judging._verify", "certify_plan")]:
        try:
            target = importlib.import_module(module)
        except ImportError:
            continue
        if hasattr(target, name):
            monkeypatch.setattr(target, name, _stub)


def _runner() -> CliRunner:
    if "mix_stderr" in inspect.signature(CliRunner.__init__).parameters:
        return CliRunner(mix_stderr=False)
    return CliRunner()


#: What the fuzz saw: runs, then exit codes (for the closing note; printed with -s).
SEEN: dict[str, int] = {}


def run(folder: Path, args: list[str], outputs: tuple[str, ...] = ()) -> int:
    """Run ``stlplan args`` in ``folder`` and check the contract; the exit code."""
    before = {p.name for p in folder.iterdir()}
    peak_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    here = os.getcwd()
    os.chdir(folder)
    try:
        result = _runner().invoke(app, args)
        code = result.exit_code
        stdout, stderr = result.stdout, result.stderr
        exception = result.exception
    except _Reached:
        code, stdout, stderr, exception = -1, "", "", None
    finally:
        os.chdir(here)
    SEEN["runs"] = SEEN.get("runs", 0) + 1
    SEEN[f"exit {code}"] = SEEN.get(f"exit {code}", 0) + 1
    shown = f"args={args!r}\nstdout={stdout[-2000:]}\nstderr={stderr[-2000:]}"
    assert "Traceback" not in stdout + stderr, shown
    if exception is not None:
        assert isinstance(exception, SystemExit), f"{exception!r}\n{shown}"
    assert code in (-1, 0, 1, 2, 3, 4), shown
    if code == 2:
        named_file = any(a in stderr for a in args if "." in a and len(a) > 2)
        assert LOCATED.search(stderr) or named_file, shown
    if code == 3:
        assert "STLPLAN_DEBUG" not in stderr, shown  # an unexpected exception: a bug
    after = {p.name for p in folder.iterdir()}
    assert after - before <= set(outputs), f"new files {after - before}\n{shown}"
    # The process's high-water mark may already be high from earlier tests in the same
    # pytest process: what this run may add to it is bounded.
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    grown = peak - peak_before
    assert grown < PEAK_RSS, f"peak memory grew by {grown / 2**30:.1f} GiB\n{shown}"
    return code


# ----------------------------------------------------------------------------- mutations

_TOKEN = re.compile(r"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?|[A-Za-z_][A-Za-z0-9_]*|[^\sA-Za-z0-9]")
_JUNK = [*list("[]{}:,'\"&*!|>-#\t\\%@`"), "\x00", "é", "\ufeff", "\r", "\n  ", ": :"]


@st.composite
def mutated(draw, texts: list[str], most: int = 3) -> str:
    """One of ``texts`` with up to ``most`` random line, token or character edits."""
    text = draw(st.sampled_from(texts))
    for _ in range(draw(st.integers(1, most))):
        lines = text.split("\n")
        kind = draw(st.sampled_from(["delete", "duplicate", "swap", "token", "token",
                                     "token", "junk", "truncate"]))
        i = draw(st.integers(0, max(0, len(lines) - 1)))
        if kind == "delete" and len(lines) > 1:
            del lines[i]
        elif kind == "duplicate":
            lines.insert(i, lines[i])
        elif kind == "swap":
            j = draw(st.integers(0, max(0, len(lines) - 1)))
            lines[i], lines[j] = lines[j], lines[i]
        elif kind == "token":
            matches = list(_TOKEN.finditer(text))
            if matches:
                m = draw(st.sampled_from(matches))
                pool = NASTY + [x.group() for x in matches[:200]]
                new = draw(st.sampled_from(pool))
                text = text[:m.start()] + new + text[m.end():]
                continue
        elif kind == "junk":
            pos = draw(st.integers(0, len(text)))
            text = text[:pos] + draw(st.sampled_from(_JUNK)) + text[pos:]
            continue
        elif kind == "truncate":
            text = text[:draw(st.integers(0, len(text)))]
            continue
        text = "\n".join(lines)
    return text


# ----------------------------------------------------------------------------- check


@settings(FUZZ, max_examples=150 * SCALE)
@given(mutated(MISSION_TEXTS))
def test_check_on_mutated_missions(tmp_path_factory, text):
    folder = tmp_path_factory.mktemp("check")
    (folder / "m.yaml").write_text(text, encoding="utf-8", errors="surrogatepass")
    run(folder, ["check", "m.yaml"])


SPECS = [
    "F[0, 2] x > 1 and G y < 3",
    "G[0, 1] (x > 0 implies F[0, 0.5] y >= 1)",
    "(x > 0 until[0, 1] y > 2) or not H[0, 1] x <= 0",
    "abs(x - y) <= 0.5 iff O[0.5, 1] norm(x, y) > 1",
    "always (x * 2 + y / 3 - sqrt(abs(y)) > min(x, y))",
    "x > 0 since[0, 1s] y > 0 and eventually[100ms, 1] exp(x) < 10",
]


@st.composite
def csv_text(draw) -> str:
    """A small trace, often mangled: bad cells, ragged rows, odd headers, BOMs, quotes."""
    header = draw(st.sampled_from([["t", "x", "y"], ["x", "y"], ["t", "x"], ["t", "x", "x"],
                                   ["t", "x", "y", ""], ["\ufefft", "x", "y"]]))
    rows = draw(st.integers(0, 6))
    clean = draw(st.integers(0, 9)) < 6  # most traces are well formed, so specs get evaluated
    numbers = st.floats(-1e3, 1e3, allow_nan=False, width=32).map(repr)
    cells = numbers if clean else st.one_of(
        numbers, st.sampled_from([*NASTY, '"1"', '"a\nb"', "1,2"]))
    body = []
    for r in range(rows):
        row = [str(r * 0.5) if name.endswith("t") else draw(cells) for name in header]
        if not clean and draw(st.integers(0, 9)) == 0:
            row = row[:-1]
        body.append(",".join(row))
    text = "\n".join([",".join(header), *body]) + "\n"
    if not clean and draw(st.booleans()):
        text = draw(mutated([text], most=2))
    return text


OPTION_VALUES = st.sampled_from([*NASTY, "0.5", "start", "all", "previous", "linear"])


@settings(FUZZ, max_examples=200 * SCALE)
@given(spec=st.one_of(st.sampled_from(SPECS), mutated(SPECS, most=2)), trace=csv_text(),
       dt=st.one_of(st.none(), OPTION_VALUES), smoothing=st.one_of(st.none(), OPTION_VALUES),
       at=st.one_of(st.none(), st.sampled_from(["start", "all", "end"])),
       resample=st.one_of(st.none(), st.sampled_from(["refuse", "previous", "linear", "x"])),
       as_json=st.booleans(), from_file=st.booleans())
def test_eval_on_random_specs_traces_and_options(tmp_path_factory, spec, trace, dt, smoothing,
                                                 at, resample, as_json, from_file):
    folder = tmp_path_factory.mktemp("eval")
    (folder / "t.csv").write_text(trace, encoding="utf-8", errors="surrogatepass")
    args = ["eval"]
    if from_file:
        (folder / "s.stl").write_text(spec, encoding="utf-8", errors="surrogatepass")
        args.append("@s.stl")
    else:
        args.append(spec)
    args += ["--trace", "t.csv"]
    for option, value in (("--dt", dt), ("--smoothing", smoothing), ("--at", at),
                          ("--resample", resample)):
        if value is not None:
            args += [option, value]
    if as_json:
        args.append("--json")
    if smoothing is not None and "x" not in trace:  # keep JAX compilations rare
        return
    run(folder, args)


# ----------------------------------------------------------------------------- the parser

WORDS = ["x", "y", "1", "0.5", "1e308", "1e999", "and", "or", "not", "implies", "iff", "->",
         "F", "G", "O", "H", "until", "since", "release", "U", "[0, 1]", "[1, 0]", "[0, inf]",
         "[-1, 2]", "[0, 1 x]", "[0, 5min]", "(", ")", "(", ")", "<", "<=", ">", ">=", "==",
         "!=", "=", "+", "-", "*", "/", "^", "abs(", "norm(", "min(", "log(", "foo(", ",",
         "true", "false", "forall r in g:", "exists (a, b) in zip(g, g):", "inside(", "outside(",
         "r", "g", "#", "\n", "@", "é", "inf"]


@settings(FUZZ, max_examples=400 * SCALE)
@given(st.lists(st.sampled_from(WORDS), min_size=1, max_size=40))
def test_the_parser_returns_a_formula_or_a_located_error(words):
    from stlcg_cli.errors import SpecError
    from stlcg_cli.stl.parser import parse_formula

    text = " ".join(words)
    regions = {"r": {"ball": {"center": {"x": 0, "y": 0}, "radius": 1}}}
    try:
        parse_formula(text, {"f": parse_formula("x > 0")}, regions=regions,
                      groups={"g": ["r"]})
    except SpecError as err:
        assert err.line is not None and err.column is not None, (text, str(err))
    SEEN["parses"] = SEEN.get("parses", 0) + 1


# ----------------------------------------------------------------------------- plan files


def _plan_text(mission_text: str) -> str:
    from stlcg_cli.judging import SCHEMA_VERSION, mission_digest
    from stlcg_cli.mission.loader import parse_mission
    from stlcg_cli.mission.spaces import design_space

    space = design_space(parse_mission(mission_text, "m.yaml"))
    return json.dumps({"schema_version": SCHEMA_VERSION,
                       "mission": {"text": mission_text, "sha256": mission_digest(mission_text)},
                       "theta": {k: v.tolist() for k, v in space.init.items()},
                       "settings": {"smoothing": 1000.0}}, indent=1)


PLAN_TEXTS = [_plan_text((ROOT / "specs/reach-avoid-2d.yaml").read_text())]

COMMAND_OPTIONS = {
    "verify": ["--chi", "--samples", "--seed", "--max-boxes", "--time-limit"],
    "falsify": ["--budget", "--restarts", "--iterations", "--seed"],
    "certify": ["--max-boxes", "--tolerance", "--time-limit", "--seed"],
    "simulate": ["--chi"],
    "plan": ["--method", "--seed", "--initial-examples", "--max-rounds", "--smoothing",
             "--inner-iterations", "--objective", "--dr-examples", "--tolerance",
             "--time-limit", "--facets", "--search", "--starts"],
}


@settings(FUZZ, max_examples=120 * SCALE)
@given(command=st.sampled_from(sorted(COMMAND_OPTIONS)), data=st.data())
def test_planning_commands_check_their_inputs(tmp_path_factory, command, data):
    folder = tmp_path_factory.mktemp(command)
    if command == "plan" or (command == "simulate" and data.draw(st.booleans())):
        text = data.draw(st.one_of(st.sampled_from(MISSION_TEXTS[:3]),
                                   mutated(MISSION_TEXTS[:3], most=1)))
        name = "m.yaml"
    else:
        text = data.draw(st.one_of(st.sampled_from(PLAN_TEXTS), mutated(PLAN_TEXTS, most=2)))
        name = "p.json"
    (folder / name).write_text(text, encoding="utf-8", errors="surrogatepass")
    args = [command, name]
    outputs: tuple[str, ...] = ()
    for option in data.draw(st.lists(st.sampled_from(COMMAND_OPTIONS[command]), max_size=3,
                                     unique=True)):
        value = data.draw(OPTION_VALUES)
        if option == "--chi":
            value = data.draw(st.sampled_from(["px", "py", "wx", "vx", "zz"])) + "=" + value
        args += [option, value]
    if data.draw(st.booleans()):
        out = data.draw(st.sampled_from(["out.json", "out.csv", "sub/out.json", "../out.json",
                                         name, "out.txt"]))
        if command != "verify":
            args += ["--output", out]
            outputs = (out.split("/")[0],) if "/" not in out else ()
    run(folder, args, outputs)


@settings(FUZZ, max_examples=40 * SCALE)
@given(rows=st.lists(st.dictionaries(st.sampled_from(["px", "py", "wx", "vx", "zz"]),
                                     st.one_of(st.floats(), st.text(max_size=3),
                                               st.booleans(), st.none(),
                                               st.lists(st.floats(), max_size=3))),
                     max_size=3),
       raw=st.one_of(st.none(), st.sampled_from(NASTY)))
def test_simulate_chi_files(tmp_path_factory, rows, raw):
    folder = tmp_path_factory.mktemp("chi")
    (folder / "m.yaml").write_text(MISSION_TEXTS[0], encoding="utf-8")
    text = raw if raw is not None else json.dumps(rows)
    (folder / "chi.json").write_text(text, encoding="utf-8")
    run(folder, ["simulate", "m.yaml", "--chi-file", "chi.json"])


# ------------------------------------------------------ issue 23: hostile files and strings


def _special(path: Path, kind: str) -> int:
    """Make a node that is not a regular file; its type, to check it is left alone."""
    import stat

    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "device":  # a private /dev/null (1, 3), never the machine's own
        os.mknod(path, stat.S_IFCHR | 0o600, os.makedev(1, 3))
    elif kind == "folder":
        path.mkdir()
    else:  # a link to a private device
        os.mknod(path.with_name("dev"), stat.S_IFCHR | 0o600, os.makedev(1, 3))
        path.symlink_to("dev")
    return stat.S_IFMT(os.lstat(path).st_mode)


@settings(FUZZ, max_examples=30 * SCALE)
@given(command=st.sampled_from(["plan", "falsify", "certify", "simulate", "check", "verify",
                                "plot"]),
       kind=st.sampled_from(["fifo", "device", "folder", "link"]),
       name=st.sampled_from(["out.json", "out.csv", "r.xml", "o.png"]))
def test_outputs_that_are_not_regular_files_are_refused_and_left_alone(tmp_path_factory,
                                                                       command, kind, name):
    folder = tmp_path_factory.mktemp("special")
    (folder / "m.yaml").write_text(MISSION_TEXTS[0], encoding="utf-8")
    (folder / "p.json").write_text(PLAN_TEXTS[0], encoding="utf-8")
    node = folder / name
    mode = _special(node, kind)
    subject = "p.json" if command in ("falsify", "certify", "verify", "plot") else "m.yaml"
    option = "--junit" if command in ("check", "verify") else "-o"
    code = run(folder, [command, subject, option, name])
    assert code == 2
    import stat

    assert stat.S_IFMT(os.lstat(node).st_mode) == mode


#: Pieces of hostile text: line breaks of every kind, forged commands, escapes, blanks.
FORGING = ["\n", "\r", "\r\n", "\x0b", "\x0c", "\x1c", "\x85", "\u2028", "\u2029", "\x00",
           "\x1b[2J", "::error file=x.yaml,line=1::FORGED", "::notice::FORGED", "  ::", "::",
           "%0A", "%", ",", ":", "é", "\ud800", "\ufffe", "a", " ", "\t"]


def _recording(monkeypatch) -> list[str]:
    import stlcg_cli.reports.github as github

    made: list[str] = []
    real = github.workflow_command

    def record(*args, **kwargs):
        made.append(real(*args, **kwargs))
        return made[-1]

    monkeypatch.setattr(github, "workflow_command", record)
    return made


@settings(FUZZ, max_examples=60 * SCALE)
@given(pieces=st.lists(st.sampled_from(FORGING), min_size=1, max_size=6),
       where=st.sampled_from(["name", "key", "file", "spec", "block", "value"]),
       as_json=st.booleans())
def test_no_user_text_forges_a_workflow_command(tmp_path_factory, pieces, where, as_json):
    import json as _json

    hostile = "".join(pieces)
    folder = tmp_path_factory.mktemp("forge")
    text, args = MISSION_TEXTS[0], ["check"]
    file = "m.yaml"
    if where == "name":
        text = re.sub(r"(?m)^name: .*$", lambda m: "name: " + _json.dumps(hostile), text,
                      count=1)
    elif where == "key":
        text += _json.dumps(hostile) + ": 1\n"
    elif where == "file":
        # an argv byte that is not UTF-8 arrives as a surrogate escape (\udcff)
        file = "".join(c for c in hostile if c not in "/\x00").replace("\ud800", "\udcff")
        file += ".yaml"
    elif where == "block":
        text += "extra: |\n" + "".join(f"  {line}\n" for line in hostile.splitlines() or [""])
    elif where == "value":
        text = text.replace("dynamics:", "dynamics: " + _json.dumps(hostile) + "\nx_:", 1)
    if where == "spec":
        (folder / "s.stl").write_text("x > 0 and\n" + hostile + "\n", encoding="utf-8",
                                      errors="surrogatepass")
        args.append("@s.stl")
    else:
        (folder / file).write_text(text, encoding="utf-8", errors="surrogatepass")
        args.append(file)
    args += ["--github"] + (["--json"] if as_json else [])
    with pytest.MonkeyPatch.context() as patch:
        made = _recording(patch)
        here = os.getcwd()
        os.chdir(folder)
        try:
            result = _runner().invoke(app, args)
        finally:
            os.chdir(here)
    SEEN["forgery checks"] = SEEN.get("forgery checks", 0) + 1
    assert result.exit_code in (0, 2), result.output
    assert "Traceback" not in result.stdout + result.stderr
    for stream in (result.stdout, result.stderr):
        for line in stream.splitlines():
            if line.lstrip().startswith("::"):
                assert line in made, f"forged {line!r} from {hostile!r} in {where}"


@settings(FUZZ, max_examples=25 * SCALE)
@given(kind=st.sampled_from(["quantifiers", "aliases", "deep", "recursive"]),
       width=st.integers(2, 12), depth=st.integers(2, 12))
def test_expansion_bombs_are_refused_before_the_work(tmp_path_factory, kind, width, depth):
    import time

    folder = tmp_path_factory.mktemp("bomb")
    regions = "".join(f"  r{i}: {{ball: {{center: {{px: {i}, py: 0}}, radius: 0.5}}}}\n"
                      for i in range(width))
    group = "  g: [" + ", ".join(f"r{i}" for i in range(width)) + "]\n"
    spec = '"F (d <= 0.5)"'
    if kind == "quantifiers":
        spec = '"G (' + "".join(f"forall v{d} in g: " for d in range(depth)) + \
            f'inside(v{depth - 1}))"'
    elif kind == "aliases":
        group += "  a0: &a0 [" + ", ".join(["r0"] * width) + "]\n" + "".join(
            f"  a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * width) + "]\n"
            for i in range(1, depth))
    elif kind == "deep":
        group += "  deep: " + "[" * (depth * 40) + "r0" + "]" * (depth * 40) + "\n"
    else:
        group += "  loop: &loop [r0, [*loop]]\n"
    text = (MISSION_TEXTS[0].split("spec:")[0] + "regions:\n" + regions + "groups:\n" + group
            + "spec: " + spec + "\n" + "design:" + MISSION_TEXTS[0].split("design:", 1)[1])
    (folder / "m.yaml").write_text(text, encoding="utf-8")
    start = time.perf_counter()
    code = run(folder, ["check", "m.yaml"])
    assert time.perf_counter() - start < 20
    big = (kind == "quantifiers" and width ** depth > 10_000) or \
        (kind == "aliases" and width ** depth > 1_000_000) or \
        (kind == "deep" and depth * 40 > 98) or kind == "recursive"
    if big:
        assert code == 2


@settings(FUZZ, max_examples=12 * SCALE)
@given(damage=st.lists(st.tuples(st.sampled_from(["flip", "truncate", "append", "zero"]),
                                 st.floats(0, 1)), min_size=1, max_size=3))
def test_a_damaged_kept_lowering_is_never_a_failure(tmp_path_factory, damage):
    import jax
    import jax.numpy as jnp

    from stlcg_cli import lowerings as _lowerings

    folder = tmp_path_factory.mktemp("kept")

    def f(x):
        return jnp.cumsum(jnp.sin(x) * 2.0)

    args = (jnp.arange(5.0),)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(_lowerings, "lowerings_dir", lambda: folder)
        want = _lowerings.compile_kept(jax.jit(f), args, "fuzz")(*args)
        (path,) = folder.iterdir()
        data = bytearray(path.read_bytes())
        for how, where in damage:
            at = min(int(where * len(data)), max(len(data) - 1, 0))
            if how == "flip" and data:
                data[at] ^= 0xFF
            elif how == "truncate":
                data = data[:at]
            elif how == "append":
                data += b"\x00junk"
            else:
                data[at:at + 8] = bytes(min(8, len(data) - at))
        path.write_bytes(bytes(data))
        got = _lowerings.compile_kept(jax.jit(f), args, "fuzz")(*args)
    np.testing.assert_array_equal(np.asarray(got), np.asarray(want))


@settings(FUZZ, max_examples=8 * SCALE)
@given(runs=st.lists(st.lists(st.integers(0, 6), min_size=1, max_size=5), min_size=2,
                     max_size=4))
def test_concurrent_benches_on_one_folder_never_duplicate_a_row(tmp_path_factory, runs):
    """Benches started together on one folder (threads standing in for processes; the lock is
    per open file, so it holds between them): each runs or is refused, and the folder ends
    with one valid row per trial that ran."""
    import threading

    import stlcg_cli.bench.trials as trials_module
    from stlcg_cli.bench.trials import Trial, read_rows, run_bench
    from stlcg_cli.errors import SpecError

    folder = tmp_path_factory.mktemp("benches")
    mission = folder / "m.yaml"
    mission.write_text(MISSION_TEXTS[0], encoding="utf-8")
    ran: list[int] = []

    def fake(trial, plans_dir=None):
        ran.append(trial.seed)
        threading.Event().wait(0.01)
        return {"mission": "x", "method": trial.method, "seed": trial.seed,
                **trials_module.trial_identity(trial), "success": True, "judge_rho": 0.1,
                "wall_s": 0.0, "compile_s": 0.0, "examples": 1}

    outcomes: list[str] = []

    def bench(seeds):
        try:
            run_bench([Trial(str(mission), "nominal", s) for s in seeds], folder / "out")
            outcomes.append("ran")
        except SpecError as err:
            assert "another stlplan bench" in err.message
            outcomes.append("refused")

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(trials_module, "run_trial", fake)
        threads = [threading.Thread(target=bench, args=(seeds,)) for seeds in runs]
        for t in threads:
            t.start()
        for t in threads:
            t.join(60)
        rows = read_rows(folder / "out" / "results.jsonl")
        lines = (folder / "out" / "results.jsonl").read_text().splitlines()
    assert "ran" in outcomes and len(outcomes) == len(runs)
    assert len(lines) == len(rows) == len({r["seed"] for r in rows}) == len(ran)
    assert len(ran) == len(set(ran))  # no trial ran twice


NAMES = st.text(st.characters(blacklist_categories=["Cc"], blacklist_characters="\"\\"),
                min_size=1, max_size=12)


@settings(FUZZ, max_examples=30 * SCALE)
@given(name=st.one_of(NAMES, st.sampled_from(["é", "\\ud800", "日本", "\\U0001F600", "a\\x1b"])),
       charset=st.sampled_from(["ascii", "latin-1", "utf-8", "cp1252"]),
       github=st.booleans())
def test_any_name_prints_on_any_terminal_encoding(tmp_path_factory, name, charset, github):
    import xml.etree.ElementTree as ET

    folder = tmp_path_factory.mktemp("encodings")
    text = re.sub(r"(?m)^name: .*$", lambda m: f'name: "{name}"', MISSION_TEXTS[0], count=1)
    (folder / "m.yaml").write_text(text, encoding="utf-8")
    args = ["check", "m.yaml", "--junit", "r.xml", *(["--github"] if github else [])]
    here = os.getcwd()
    os.chdir(folder)
    try:
        kwargs = {"charset": charset}
        if "mix_stderr" in inspect.signature(CliRunner.__init__).parameters:
            kwargs["mix_stderr"] = False
        result = CliRunner(**kwargs).invoke(app, args)
    finally:
        os.chdir(here)
    assert result.exception is None or isinstance(result.exception, SystemExit), \
        repr(result.exception)
    assert result.exit_code in (0, 2), result.output
    if result.exit_code == 0:
        ET.parse(folder / "r.xml")  # written, and XML can hold it


@settings(FUZZ, max_examples=6 * SCALE)
@given(stream=st.sampled_from(["stdout closed", "stderr closed", "both closed", "stdout full",
                               "stdout pipe closed", "stdin closed"]),
       command=st.sampled_from([["check", "m.yaml", "bad.yaml", "--json"], ["--help"],
                                ["eval", "x > 0", "--trace", "t.csv", "--json", "--dt", "1"]]))
def test_closed_full_and_broken_streams_keep_the_contract(tmp_path_factory, stream, command):
    """A real process with a standard stream closed, full or broken: an exit code from the
    contract, never a traceback, and stdout (when there is one) holds only valid JSON."""
    import stat
    import subprocess
    import sys

    folder = tmp_path_factory.mktemp("streams")
    (folder / "m.yaml").write_text(MISSION_TEXTS[0], encoding="utf-8")
    (folder / "bad.yaml").write_text("name: [\n", encoding="utf-8")
    (folder / "t.csv").write_text("x\n" + "1\n" * 5000, encoding="utf-8")
    os.mknod(folder / "full", stat.S_IFCHR | 0o600, os.makedev(1, 7))  # a private /dev/full
    argv = " ".join(f"'{a}'" for a in [sys.executable, "-c",
                                      "from stlcg_cli.cli.app import main; main()", *command])
    redirect = {"stdout closed": ">&-", "stderr closed": "2>&-", "both closed": ">&- 2>&-",
                "stdout full": "> full", "stdout pipe closed": "| head -c 1 > /dev/null",
                "stdin closed": "<&-"}[stream]
    script = f"{argv} {redirect} 2> err.txt; echo $? > rc.txt" if "stderr" not in stream \
        and "both" not in stream else f"{argv} {redirect}; echo $? > rc.txt"
    if stream == "stdout pipe closed":
        script = f"{argv} 2> err.txt {redirect}; echo ${{PIPESTATUS[0]}} > rc.txt"
    proc = subprocess.run(["bash", "-c", script], cwd=folder, capture_output=True, text=True,
                          env={**os.environ, "STLPLAN_NO_CACHE": "1"}, timeout=120)
    code = int((folder / "rc.txt").read_text())
    err = (folder / "err.txt").read_text() if (folder / "err.txt").exists() else proc.stderr
    SEEN[f"stream {stream}"] = SEEN.get(f"stream {stream}", 0) + 1
    assert code in (0, 1, 2, 3, 141), (stream, command, code, err)
    assert "Traceback" not in err + proc.stdout and "Exception ignored" not in err
    if stream in ("stderr closed", "stdin closed") and "--json" in command:
        json.loads(proc.stdout)  # only JSON, no error message in it
    if stream == "stdout full":
        assert code == 3 and "cannot write" in err


def test_report_what_the_fuzz_saw(capsys):
    # runs last in this file (pytest keeps file order): the counts for the closing note
    with capsys.disabled():
        print(f"\nfuzz: {SEEN}")
