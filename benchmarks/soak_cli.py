"""A soak of fresh `stlplan` processes on hostile inputs, each result judged by the contract.

    python benchmarks/soak_cli.py --runs 5000 --jobs 2 [--seed 0] [--out soak.json]

Every run is a new process (`python -c "from stlcg_cli.cli.app import main; main()" ...`)
in a folder of its own, on an input drawn from one of the classes below (mostly the cheap
commands, check, eval and falsify, on tiny missions). Each result is classified against the
README's contract ("Limits, exit codes and signals"):

* the exit code is one the input's class allows (bad input: 2; a stream that cannot be
  written: 3 or 141; ...);
* no traceback, no "Exception ignored", no unexpected-exception message (the
  "set STLPLAN_DEBUG=1" path is a bug);
* with --json, stdout is valid JSON (or empty);
* no file is written outside the run's target (a sibling folder stands for "outside"; the
  run's folder may gain only the outputs its command line names), no temporary is left, and
  a node that is not a regular file is left as it was;
* no line on stdout or stderr is a forged GitHub workflow command (the hostile texts use
  command forms stlplan never prints: ``::notice``, ``::error::FORGED``, ``title=FORGED``,
  ``file=FORGED``, or a command after leading blanks);
* a run ends within its timeout (a hang is off the contract), and the class's own check
  holds (a JUnit report parses, a bench folder has one row per trial, ...).

Prints a table of runs per class with their exit codes and every off-contract result, and
writes the same as JSON with --out. The exit status is 1 if any result was off contract.
"""

from __future__ import annotations

import argparse
import collections
import concurrent.futures
import hashlib
import json
import os
import random
import re
import shutil
import stat
import subprocess
import sys
import tempfile
import threading
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

STLPLAN = [sys.executable, "-c", "from stlcg_cli.cli.app import main; main()"]

MISSION = """\
name: tiny
dynamics: {model: single-integrator}
time: {horizon: 1.0, dt: 0.5}
signals: {d: "norm(px - 1, py)"}
spec: "F (d <= 0.5)"
design:
  kind: open-loop
  input_bounds: {vx: [-2, 2], vy: [-2, 2]}
exogenous:
  initial_state: {px: [-0.1, 0.1], py: [-0.1, 0.1]}
planner: {initial_examples: 2, max_rounds: 2, inner_iterations: 20}
"""

#: Forged commands, in forms stlplan never prints itself.
FORGERIES = ["::notice::FORGED", "::error::FORGED", "::error title=FORGED::x",
             "::warning file=FORGED.yaml,line=1::x", "  ::error::FORGED", "\t::notice::x"]
BREAKS = ["\n", "\r", "\r\n", "\x0b", "\x0c", "\x1c", "\x85", "\u2028", "\u2029"]
ODD = ["é", "日本", "\U0001f600", "\x1b[2J", "%0A", "%", ",", ":", "\\", "'", "\t", " "]
_FORGED = re.compile(r"^(\s+::|::notice|::error::FORGED|::\w+ (title|file)=FORGED)")


@dataclass
class Case:
    """One run: the command line (or a shell line with $STLPLAN), what it may do, checks."""

    kind: str
    args: list[str]
    codes: set[int]
    outputs: set[str] = field(default_factory=set)  # names the run's folder may gain
    shell: str | None = None  # a bash line; stdout/stderr go to out.txt / err.txt
    env: dict[str, str] = field(default_factory=dict)
    timeout: float = 60.0
    check: Callable[[Path, subprocess.CompletedProcess[str]], str | None] | None = None
    setup: Callable[[Path], None] | None = None  # run just before the process starts


# ------------------------------------------------------------------------------ inputs


def hostile(rng: random.Random, size: int = 4) -> str:
    pieces = [rng.choice(BREAKS) + rng.choice(FORGERIES) for _ in range(rng.randint(1, 2))]
    pieces += [rng.choice(ODD) for _ in range(rng.randint(0, size))]
    rng.shuffle(pieces)
    return "".join(pieces)


def mission_text(name: str = "tiny", extra: str = "") -> str:
    return MISSION.replace("name: tiny", "name: " + json.dumps(name)) + extra


def plan_text(mission_yaml: str = MISSION, **parts: object) -> str:
    """A plan file for ``mission_yaml`` (the initial open-loop design, zeros), with ``parts``
    of the document replaced."""
    digest = hashlib.sha256(mission_yaml.encode()).hexdigest()
    doc: dict[str, object] = {
        "schema_version": 1,
        "mission": {"text": mission_yaml, "sha256": digest},
        "theta": {"u": [[0.0, 0.0], [0.0, 0.0]]},
    }
    doc.update(parts)
    return json.dumps(doc)


def mutate(rng: random.Random, text: str) -> str:
    lines = text.split("\n")
    for _ in range(rng.randint(1, 3)):
        i = rng.randrange(len(lines))
        how = rng.choice(["delete", "duplicate", "junk", "token", "truncate"])
        if how == "delete" and len(lines) > 1:
            del lines[i]
        elif how == "duplicate":
            lines.insert(i, lines[i])
        elif how == "junk":
            at = rng.randint(0, len(lines[i]))
            junk = rng.choice(["[", "]", "{", "}", ":", "&a", "*a", "!!python/x", "\t", "'",
                               '"', "<<: *a", "- ", "1e999", "nan", "-1", "1e-320"])
            lines[i] = lines[i][:at] + junk + lines[i][at:]
        elif how == "token":
            lines[i] = re.sub(r"-?\d+(\.\d+)?", lambda m: rng.choice(
                ["0", "-1", "1e308", "1e-320", "nan", "9" * 80, "0.25"]), lines[i], count=1)
        else:
            lines[i] = lines[i][: rng.randint(0, len(lines[i]))]
    return "\n".join(lines)


def special(path: Path, kind: str) -> None:
    """A node that is not a regular file (private device nodes: never the machine's own)."""
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "null":
        os.mknod(path, stat.S_IFCHR | 0o600, os.makedev(1, 3))
    elif kind == "folder":
        path.mkdir()
    else:
        os.mknod(path.parent / "dev", stat.S_IFCHR | 0o600, os.makedev(1, 3))
        path.symlink_to("dev")


# ------------------------------------------------------------------------------ classes


def forged_annotation(rng: random.Random, work: Path) -> Case:
    where = rng.choice(["name", "key", "file", "spec", "block"])
    text, target = mission_text(), "m.yaml"
    if where == "name":
        text = mission_text(hostile(rng))
    elif where == "key":
        text += json.dumps("k" + hostile(rng)) + ": 1\n"
    elif where == "block":
        text += "note: |\n" + "".join(f"  {line}\n" for line in
                                      ["x", *rng.choice(FORGERIES).split("\n")])
    elif where == "file":
        target = "".join(c for c in hostile(rng) if c not in "/\x00") + ".yaml"
    if where == "spec":
        (work / "s.stl").write_text("x > 0 and\n" + rng.choice(FORGERIES) + "\n")
        args = ["check", "@s.stl"]
    else:
        (work / target).write_text(text, encoding="utf-8")
        args = ["check", target]
    args += ["--github"] + (["--json"] if rng.random() < 0.4 else [])
    if rng.random() < 0.3:
        args += ["--junit", "r.xml"]
    return Case("forged annotation", args, {0, 2}, {"r.xml"}, check=junit_parses)


def junit_parses(work: Path, proc: subprocess.CompletedProcess[str]) -> str | None:
    if (work / "r.xml").exists():
        try:
            ET.parse(work / "r.xml")
        except ET.ParseError as err:
            return f"the JUnit report does not parse: {err}"
    return None


def special_output(rng: random.Random, work: Path) -> Case:
    (work / "m.yaml").write_text(MISSION)
    (work / "p.json").write_text(plan_text())
    node = rng.choice(["out.json", "r.xml", "o.csv"])
    kind = rng.choice(["fifo", "null", "folder", "link"])
    special(work / node, kind)
    mode = stat.S_IFMT(os.lstat(work / node).st_mode)
    command = rng.choice(["plan", "falsify", "certify", "simulate", "check", "verify"])
    subject = "p.json" if command in ("falsify", "certify", "verify") else "m.yaml"
    option = "--junit" if command in ("check", "verify") else "-o"

    def intact(folder: Path, proc: subprocess.CompletedProcess[str]) -> str | None:
        now = stat.S_IFMT(os.lstat(folder / node).st_mode)
        return None if now == mode else f"{node} ({kind}) was replaced"

    return Case("special-file output", [command, subject, option, node], {2}, check=intact,
                timeout=120)


def same_file(rng: random.Random, work: Path) -> Case:
    (work / "m.yaml").write_text(MISSION)
    (work / "p.json").write_text(plan_text())
    args = rng.choice([
        ["falsify", "p.json", "-o", "r.json", "--junit", "r.json"],
        ["falsify", "p.json", "-o", "r.json", "--junit", "./r.json"],
        ["certify", "p.json", "--junit", "p.json"],
        ["plan", "m.yaml", "-o", "m.yaml"],
        ["simulate", "m.yaml", "-o", "./m.yaml"],
        ["check", "m.yaml", "--junit", "m.yaml"],
        ["plot", "p.json", "-o", "p.json"],
    ])
    return Case("same file twice", args, {2})


def expansion_bomb(rng: random.Random, work: Path) -> Case:
    kind = rng.choice(["quantifiers", "aliases", "deep", "recursive", "merge"])
    width, depth = rng.randint(2, 12), rng.randint(2, 10)
    regions = "".join(f"  r{i}: {{ball: {{center: {{px: {i}, py: 0}}, radius: 0.5}}}}\n"
                      for i in range(width))
    groups = "  g: [" + ", ".join(f"r{i}" for i in range(width)) + "]\n"
    spec = "F (d <= 0.5)"
    codes = {0, 2}
    if kind == "quantifiers":
        spec = "G (" + "".join(f"forall v{d} in g: " for d in range(depth)) + \
            f"inside(v{depth - 1}))"
        codes = {2} if width ** depth > 50_000 else {0, 2}
    elif kind == "aliases":
        groups += "  a0: &a0 [" + ", ".join(["r0"] * width) + "]\n" + "".join(
            f"  a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * width) + "]\n"
            for i in range(1, depth))
        codes = {2} if width ** depth > 2_000_000 else {0, 2}
    elif kind == "deep":
        n = rng.choice([150, 1_000, 10_000, 100_000])
        groups += "  deep: " + "[" * n + "r0" + "]" * n + "\n"
        codes = {2}
    elif kind == "recursive":
        groups += rng.choice(["  loop: &l [r0, *l]\n", "  loop: &l [[r0, [*l]]]\n"])
        codes = {2}
    else:
        regions += "  base: &b {ball: {center: {px: 1, py: 0}, radius: 0.5}}\n" \
                   "  near: {<<: *b, ball: {center: {px: 2, py: 0}, radius: 0.2}}\n"
        codes = {0}
    text = MISSION.replace("spec:", "regions:\n" + regions + "groups:\n" + groups + "spec:")
    text = text.replace('spec: "F (d <= 0.5)"', f'spec: "{spec}"')
    (work / "m.yaml").write_text(text)
    return Case(f"expansion bomb ({kind})", ["check", "m.yaml"], codes, timeout=30)


def bad_numbers(rng: random.Random, work: Path) -> Case:
    (work / "m.yaml").write_text(MISSION)
    (work / "p.json").write_text(plan_text())
    (work / "t.csv").write_text("t,x\n0,1\n0.5,2\n2,3\n")
    choice = rng.randrange(7)
    if choice == 0:
        return Case("limits", ["eval", "x > 0", "--trace", "t.csv", "--resample",
                               rng.choice(["linear", "previous"]), "--dt",
                               rng.choice(["1e-9", "1e-300", "5e-324", "0", "-1", "nan"])],
                    {2})
    if choice == 1:
        (work / "m.yaml").write_text(MISSION.replace("dt: 0.5", "dt: " + rng.choice(
            ["1.0e-320", "5e-324", "1e-300", "0", "-0.5", ".nan"])))
        return Case("limits", ["check", "m.yaml"], {2})
    if choice == 2:
        seed = rng.choice([str(2**63), str(2**64), "-1", str(10**30)])
        command = rng.choice(["plan", "verify", "falsify", "certify"])
        return Case("limits", [command, "m.yaml" if command == "plan" else "p.json", "--seed",
                               seed], {2})
    if choice == 3:
        return Case("limits", ["plan", "m.yaml", "--tolerance",
                               rng.choice(["nan", "inf", "-1"])], {2})
    if choice == 4:
        return Case("limits", ["eval", "x > 0", "--trace", "t.csv", "--smoothing",
                               rng.choice(["1000001", "0", "nan", "1e31"])], {2})
    if choice == 5:
        return Case("limits", ["certify", "p.json", "--tolerance",
                               rng.choice(["nan", "inf", "-1"])], {2})
    return Case("limits", ["eval", "F[0, 1] x > 0", "--trace", "t.csv", "--dt", "5e-324"],
                {2})


def deep_json(rng: random.Random, work: Path) -> Case:
    n = rng.choice([1_000, 5_000, 100_000])
    deep = "[" * n + "]" * n
    (work / "m.yaml").write_text(MISSION)
    if rng.random() < 0.5:
        (work / "p.json").write_text('{"schema_version": 1, "theta": ' + deep + "}")
        return Case("deep JSON", [rng.choice(["verify", "falsify", "certify"]), "p.json"], {2})
    (work / "chi.json").write_text(deep)
    return Case("deep JSON", ["simulate", "m.yaml", "--chi-file", "chi.json"], {2})


def plan_file_parts(rng: random.Random, work: Path) -> Case:
    part = rng.choice([{"settings": []}, {"settings": {"smoothing": "abc"}},
                       {"settings": {"smoothing": 1e9}}, {"worst_case": []},
                       {"worst_case": {"chi": {"px": "x"}}}, {"mission": None}])
    (work / "p.json").write_text(plan_text(**part))
    return Case("plan file parts", [rng.choice(["verify", "falsify", "certify"]), "p.json",
                                    "--json"], {2})


def bench_rows(rng: random.Random, work: Path) -> Case:
    folder = work / "bench"
    folder.mkdir()
    row = {"mission": "m", "method": "cg", "seed": 0, "success": True, "judge_rho": 0.1,
           "wall_s": 1.0, "compile_s": 0.5, "examples": 3}
    kind = rng.choice(["value", "missing", "fifo", "zero", "link", "many"])
    codes = {2}
    if kind == "value":  # a value the column cannot hold
        bad: dict[str, list[object]] = {
            "seed": ["x", [0], None, True, 2**64, 1.5, -1], "wall_s": ["slow", [0], None, True],
            "judge_rho": ["x", [0], None, {"a": 1}], "success": ["yes", 1, None, [True]],
            "mission": ["", None, 3, [0]], "settings": ["x", [0], True, 3]}
        key = rng.choice(sorted(bad))
        row[key] = rng.choice(bad[key])
        (folder / "results.jsonl").write_text(json.dumps(row) + "\n" + "1e400\n"[
            : rng.choice([0, 6])])
    elif kind == "missing":
        row.pop(rng.choice(["wall_s", "seed", "mission", "judge_rho"]))
        (folder / "results.jsonl").write_text(json.dumps(row) + "\n")
    elif kind == "fifo":
        os.mkfifo(folder / "results.jsonl")
    elif kind == "zero":
        os.mknod(folder / "results.jsonl", stat.S_IFCHR | 0o600, os.makedev(1, 5))
    elif kind == "link":
        (work.parent / "outside" / "r.jsonl").write_text(json.dumps(row) + "\n")
        (folder / "results.jsonl").symlink_to(work.parent / "outside" / "r.jsonl")
    else:
        (folder / "results.jsonl").write_text("".join(
            json.dumps({**row, "mission": f"m{i}"}) + "\n" for i in range(20_000)))
    if rng.random() < 0.5 or kind == "many":
        return Case(f"bench rows ({kind})", ["plot", "bench", "-o", "b.png"], codes,
                    timeout=60)
    (work / "m.yaml").write_text(MISSION)
    return Case(f"bench rows ({kind})", ["bench", "m.yaml", "--methods", "nominal", "--seeds",
                                         "0", "-o", "bench", "-q"], codes, timeout=60)


def streams(rng: random.Random, work: Path) -> Case:
    (work / "m.yaml").write_text(MISSION)
    (work / "bad.yaml").write_text("name: [\n")
    (work / "t.csv").write_text("x\n" + "1\n" * 20_000)
    os.mknod(work / "full", stat.S_IFCHR | 0o600, os.makedev(1, 7))  # a private /dev/full
    command = rng.choice([["check", "m.yaml", "bad.yaml", "--json"], ["--help"], ["--version"],
                          ["eval", "x > 0", "--trace", "t.csv", "--dt", "1", "--at", "all"],
                          ["eval", "x > 0", "--trace", "t.csv", "--json", "--dt", "1"],
                          ["check", "m.yaml", "--bogus"]])
    how = rng.choice(["stdout closed", "stderr closed", "both closed", "stdout full",
                      "pipe closed", "stdin closed"])
    redirect = {"stdout closed": ">&- 2> err.txt", "stderr closed": "> out.txt 2>&-",
                "both closed": ">&- 2>&-", "stdout full": "> full 2> err.txt",
                "pipe closed": "2> err.txt | head -c 1 > /dev/null",
                "stdin closed": "<&- > out.txt 2> err.txt"}[how]
    line = "$STLPLAN " + " ".join(f"'{a}'" for a in command) + " " + redirect
    line += "; echo ${PIPESTATUS[0]} > rc.txt"
    codes = {0, 1, 2} if how in ("stderr closed", "stdin closed", "stdout closed",
                                 "both closed") else {0, 1, 2, 3, 141}
    if how == "stdout full":
        codes = {2, 3}  # the output cannot be written (usage errors go to stderr: 2)

    def json_only(folder: Path, proc: subprocess.CompletedProcess[str]) -> str | None:
        out = folder / "out.txt"
        if "--json" in command and out.exists() and out.read_text().strip():
            try:
                json.loads(out.read_text())
            except ValueError:
                return "stdout is not only JSON"
        return None

    return Case(f"streams ({how})", command, codes, {"out.txt", "err.txt", "rc.txt"},
                shell=line, check=json_only)


def encodings(rng: random.Random, work: Path) -> Case:
    name = "".join(rng.choice([*ODD, "\\ud800", "\\udcff", "\\x00", "\\ufffe", "ok"])
                   for _ in range(rng.randint(1, 5)))
    (work / "m.yaml").write_text(MISSION.replace("name: tiny", f'name: "{name}"'))
    encoding = rng.choice(["ascii", "latin-1", "utf-8", "cp1252", "utf-16"])
    args = ["check", "m.yaml", "--junit", "r.xml"] + (["--github"] if rng.random() < .5 else [])
    return Case("encodings", args, {0, 2}, {"r.xml"}, env={"PYTHONIOENCODING": encoding},
                check=junit_parses)


def mutated_mission(rng: random.Random, work: Path) -> Case:
    (work / "m.yaml").write_text(mutate(rng, MISSION), encoding="utf-8", errors="replace")
    return Case("mutated mission", ["check", "m.yaml", *(["--json"] if rng.random() < .5
                                                         else [])], {0, 2})


def falsify_tiny(rng: random.Random, work: Path) -> Case:
    """A real (small) falsification of a real plan, with every cache maybe damaged first."""
    (work / "p.json").write_text(plan_text())
    cache = work.parent.parent / "shared-cache"
    damaged = rng.random() < 0.5

    def damage(folder: Path) -> None:
        with _CACHE_LOCK:
            for path in [*cache.glob("*-cache"), *cache.glob("lowerings/*")]:
                if rng.random() < 0.5:
                    data = bytearray(path.read_bytes())
                    if data and rng.random() < 0.5:
                        data[rng.randrange(len(data))] ^= 0xFF
                    else:
                        data = data[: rng.randint(0, len(data))]
                    path.write_bytes(bytes(data))

    def clean(folder: Path, proc: subprocess.CompletedProcess[str]) -> str | None:
        if "Error reading persistent compilation cache" in proc.stderr or \
                "deserialize" in proc.stderr:
            return "a damaged cache entry was a failure or a warning"
        return junit_parses(folder, proc)

    args = ["falsify", "p.json", "--budget", "16", "--restarts", "2", "--iterations", "5",
            *rng.choice([[], ["--json"], ["--github"], ["--junit", "r.xml"]])]
    return Case("falsify, caches " + ("damaged" if damaged else "as they are"), args, {0, 1},
                {"r.xml"}, env={"STLPLAN_CACHE_DIR": str(cache)}, timeout=180,
                check=clean, setup=damage if damaged else None)


_CACHE_LOCK = threading.Lock()


def hostile_bench(rng: random.Random, work: Path) -> Case:
    name = rng.choice(["../../X", "a/b", "/etc/passwd", "..", "x" * 300, "é\n::notice::FORGED"])
    for sub in ("one", "two"):
        (work / sub).mkdir()
        (work / sub / "m.yaml").write_text(mission_text(name))
    cache = work.parent.parent / "shared-cache"

    def one_row_per_trial(folder: Path, proc: subprocess.CompletedProcess[str]) -> str | None:
        lines = (folder / "out" / "results.jsonl").read_text().splitlines()
        plans = list((folder / "out" / "plans").iterdir())
        if len(lines) != 2 or len(plans) != 2:
            return f"{len(lines)} rows and {len(plans)} plans for 2 trials"
        return None

    return Case("bench, hostile names", ["bench", "one/m.yaml", "two/m.yaml", "--methods",
                                         "nominal", "--seeds", "0", "-o", "out", "-q"], {0},
                {"out"}, env={"STLPLAN_CACHE_DIR": str(cache)}, timeout=300,
                check=one_row_per_trial)


#: (class, weight): most runs are the cheap commands.
CLASSES: list[tuple[Callable[[random.Random, Path], Case], float]] = [
    (forged_annotation, 18), (special_output, 8), (same_file, 6), (expansion_bomb, 12),
    (bad_numbers, 10), (deep_json, 5), (plan_file_parts, 5), (bench_rows, 7), (streams, 12),
    (encodings, 8), (mutated_mission, 10), (falsify_tiny, 2.5), (hostile_bench, 0.6),
]


# ------------------------------------------------------------------------------ running


def snapshot(root: Path) -> dict[str, tuple[int, int, str]]:
    """Every path under ``root`` (links not followed): its type, size and a digest."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in [*dirnames, *filenames]:
            path = Path(dirpath) / name
            info = os.lstat(path)
            digest = ""
            if stat.S_ISREG(info.st_mode) and info.st_size < 2**20:
                digest = hashlib.sha256(path.read_bytes()).hexdigest()
            out[str(path.relative_to(root))] = (stat.S_IFMT(info.st_mode), info.st_size,
                                                digest)
    return out


def judge(case: Case, run_dir: Path, work: Path, before: dict[str, tuple[int, int, str]],
          proc: subprocess.CompletedProcess[str] | None, code: int) -> list[str]:
    problems = []
    if proc is None:
        return [f"no result within {case.timeout:.0f} s (a hang)"]
    stdout, stderr = proc.stdout, proc.stderr
    if case.shell is not None:
        stderr += (work / "err.txt").read_text(errors="replace") if (work / "err.txt").exists() \
            else ""
        stdout += (work / "out.txt").read_text(errors="replace") if (work / "out.txt").exists() \
            else ""
    if code not in case.codes:
        problems.append(f"exit {code}, allowed {sorted(case.codes)}")
    for text in (stdout, stderr):
        if "Traceback" in text or "Exception ignored" in text:
            problems.append("a traceback")
            break
    if "STLPLAN_DEBUG" in stderr:
        problems.append("an unexpected exception (exit 3 through the bug path)")
    if "--json" in case.args and case.shell is None and code in (0, 1) and stdout.strip():
        try:
            json.loads(stdout)
        except ValueError:
            problems.append("--json stdout is not valid JSON")
    for line in (stdout + "\n" + stderr).splitlines():
        if _FORGED.match(line):
            problems.append(f"a forged workflow command: {line[:80]!r}")
            break
    after = snapshot(run_dir)
    for path, entry in after.items():
        top = path.split("/")[0]
        inside = path.startswith("work/")
        name = path[len("work/"):] if inside else path
        if before.get(path) == entry:
            continue
        if not inside and top != "work":
            problems.append(f"wrote outside the target: {path}")
        elif inside and path not in before and name.split("/")[0] not in case.outputs:
            problems.append(f"an unexpected file: {name}")
        elif (inside and path in before and name.split("/")[0] not in case.outputs
              and (entry[0] != before[path][0]
                   or (entry[0] == stat.S_IFREG and entry[2] != before[path][2]))):
            problems.append(f"changed an input or a node: {name}")
    if case.check is not None:
        try:
            extra = case.check(work, proc)
        except Exception as err:  # a check that cannot even look is a failure too
            extra = f"the class's check failed: {type(err).__name__}: {err}"
        if extra:
            problems.append(extra)
    return problems


def run_one(index: int, seed: int, root: Path) -> dict[str, object]:
    """One run, judged; a failure of the soak itself is kept apart (``harness``)."""
    try:
        return _run_one(index, seed, root)
    except Exception as err:
        return {"index": index, "class": "harness", "args": [], "shell": None, "env": {},
                "code": None, "seconds": 0.0, "problems": [],
                "harness": f"{type(err).__name__}: {err}"}


def _run_one(index: int, seed: int, root: Path) -> dict[str, object]:
    rng = random.Random(f"{seed}-{index}")
    classes, weights = zip(*CLASSES)
    make = rng.choices(classes, weights)[0]
    run_dir = root / f"run-{index:05d}"
    work = run_dir / "work"
    work.mkdir(parents=True)
    (run_dir / "outside").mkdir()
    (run_dir / "outside" / "keep.txt").write_text("outside the target\n")
    case = make(rng, work)
    env = {**os.environ, "STLPLAN_CACHE_DIR": str(root / "shared-cache"), **case.env}
    env.pop("STLPLAN_DEBUG", None)
    if case.setup is not None:
        case.setup(work)
    before = snapshot(run_dir)
    start = time.perf_counter()
    proc: subprocess.CompletedProcess[str] | None
    try:
        if case.shell is not None:
            command = " ".join(f"'{part}'" for part in STLPLAN)
            proc = subprocess.run(["bash", "-c", case.shell.replace("$STLPLAN", command)],
                                  cwd=work, capture_output=True, text=True, env=env,
                                  timeout=case.timeout, errors="replace")
            code = int((work / "rc.txt").read_text().strip() or -1)
        else:
            proc = subprocess.run([*STLPLAN, *case.args], cwd=work, capture_output=True,
                                  text=True, env=env, timeout=case.timeout, errors="replace")
            code = proc.returncode
    except subprocess.TimeoutExpired:
        proc, code = None, -9
    seconds = time.perf_counter() - start
    problems = judge(case, run_dir, work, before, proc, code)
    result = {"index": index, "class": case.kind, "args": case.args, "shell": case.shell,
              "env": case.env, "code": code, "seconds": round(seconds, 2),
              "problems": problems}
    if problems and proc is not None:
        result["stderr"] = proc.stderr[-1500:]
    with _CACHE_LOCK:  # the runs' folders go; the shared cache stays
        shutil.rmtree(run_dir, ignore_errors=True)
    return result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5000)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    root = Path(tempfile.mkdtemp(prefix="stlplan-soak-"))
    (root / "shared-cache").mkdir()
    start = time.perf_counter()
    results = []
    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        futures = [pool.submit(run_one, i, args.seed, root) for i in range(args.runs)]
        for done, future in enumerate(concurrent.futures.as_completed(futures), 1):
            results.append(future.result())
            if results[-1]["problems"] or results[-1].get("harness"):  # say it now
                print(f"OFF CONTRACT: {json.dumps(results[-1], default=str)}",
                      file=sys.stderr, flush=True)
            if done % 250 == 0:
                bad = sum(bool(r["problems"]) for r in results)
                print(f"{done}/{args.runs} runs, {bad} off contract, "
                      f"{time.perf_counter() - start:.0f} s", file=sys.stderr, flush=True)
    shutil.rmtree(root, ignore_errors=True)
    results.sort(key=lambda r: r["index"])
    by_class: dict[str, collections.Counter[str]] = collections.defaultdict(collections.Counter)
    for r in results:
        by_class[str(r["class"])]["runs"] += 1
        by_class[str(r["class"])][f"exit {r['code']}"] += 1
        by_class[str(r["class"])]["off contract"] += bool(r["problems"])
    off = [r for r in results if r["problems"]]
    harness = [r for r in results if r.get("harness")]
    print(f"\n{len(results)} runs in {time.perf_counter() - start:.0f} s ({args.jobs} jobs), "
          f"{len(off)} off contract, {len(harness)} failures of the soak itself\n")
    print("| class | runs | exit codes | off contract |\n|---|---:|---|---:|")
    for kind in sorted(by_class):
        counts = by_class[kind]
        codes = ", ".join(f"{k[5:]}: {v}" for k, v in sorted(counts.items())
                          if k.startswith("exit "))
        print(f"| {kind} | {counts['runs']} | {codes} | {counts['off contract']} |")
    for r in off[:50]:
        print(f"\nOFF CONTRACT run {r['index']} ({r['class']}): {r['problems']}\n  args "
              f"{r['args']!r} shell {r['shell']!r} env {r['env']}\n  {r.get('stderr', '')}")
    for r in harness[:20]:
        print(f"\nSOAK FAILURE run {r['index']}: {r['harness']}")
    if args.out is not None:
        args.out.write_text(json.dumps({"runs": len(results), "jobs": args.jobs,
                                        "seed": args.seed, "off_contract": len(off),
                                        "harness_failures": len(harness),
                                        "classes": {k: dict(v) for k, v in by_class.items()},
                                        "off": off}, indent=1, default=str) + "\n")
    return 1 if off or harness else 0


if __name__ == "__main__":
    sys.exit(main())
