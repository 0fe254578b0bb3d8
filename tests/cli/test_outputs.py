"""Output targets: checked before any work, never outside the folder, never an input; signals."""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import time

import pytest
from typer.testing import CliRunner

from stlcg_cli.cli.app import app
from stlcg_cli.io import check_output, safe_file_name
from tests.helpers import SMALL


def run(*args, cwd=None):
    old = os.getcwd()
    if cwd is not None:
        os.chdir(cwd)
    try:
        result = CliRunner().invoke(app, [str(a) for a in args])
    finally:
        os.chdir(old)
    assert "Traceback" not in result.output, result.output
    return result


def _never_plan(monkeypatch):
    """Make planning itself an error, so a test shows the check came before any work."""
    import stlcg_cli.planning as planner

    def boom(*args, **kwargs):
        raise AssertionError("planning started")

    monkeypatch.setattr(planner, "plan", boom)


@pytest.mark.parametrize(
    "name, expected",
    [
        ("mission", "mission.plan.json"),
        ("../ESCAPED", "ESCAPED.plan.json"),
        ("/etc/passwd", "etc_passwd.plan.json"),
        ("a/../../b", "a_.._.._b.plan.json"),
        ("..", "mission.plan.json"),
        ("my mission: v2", "my_mission_v2.plan.json"),
    ],
)
def test_derived_names_stay_in_the_current_folder(name, expected):
    out = safe_file_name(name, ".plan.json")
    assert out == expected
    assert "/" not in out and not out.startswith(".")


def test_mission_name_cannot_write_outside_the_folder(tmp_path, monkeypatch):
    work = tmp_path / "work"
    work.mkdir()
    mission = work / "m.yaml"
    mission.write_text(SMALL.replace("name: small-reach", "name: ../ESCAPED"))
    assert "name: ../ESCAPED" in mission.read_text()
    result = run("plan", mission, "--quiet", "--max-rounds", "1", cwd=work)
    assert result.exit_code in (0, 1), result.output
    assert (work / "ESCAPED.plan.json").is_file()
    assert not (tmp_path / "ESCAPED.plan.json").exists()


def test_output_equal_to_an_input_is_refused(tmp_path, monkeypatch):
    _never_plan(monkeypatch)
    mission = tmp_path / "m.yaml"
    mission.write_text(SMALL)
    before = mission.read_text()
    result = run("plan", mission, "-o", mission)
    assert result.exit_code == 2 and "also an input" in result.stderr
    assert mission.read_text() == before
    # the same file through another spelling
    result = run("plan", mission, "-o", tmp_path / "." / "m.yaml")
    assert result.exit_code == 2 and "also an input" in result.stderr


@pytest.mark.parametrize("kind", ["missing-folder", "folder", "read-only"])
def test_bad_output_targets_exit_2_before_any_work(tmp_path, monkeypatch, kind):
    _never_plan(monkeypatch)
    mission = tmp_path / "m.yaml"
    mission.write_text(SMALL)
    if kind == "missing-folder":
        target, words = tmp_path / "nope" / "p.json", "does not exist"
    elif kind == "folder":
        target, words = tmp_path, "is a folder"
    else:
        if os.geteuid() == 0:
            # root writes anywhere; check the file-level rule with a real read-only folder
            # via the library function's access test instead
            locked = tmp_path / "locked"
            locked.mkdir()
            target = locked / "p.json"
            real = os.access
            monkeypatch.setattr(
                os, "access", lambda p, mode, **kw: False if str(p) == str(locked)
                else real(p, mode, **kw)
            )
            words = "not writable"
        else:
            locked = tmp_path / "locked"
            locked.mkdir()
            locked.chmod(0o500)
            target, words = locked / "p.json", "not writable"
    result = run("plan", mission, "-o", target)
    assert result.exit_code == 2, result.output
    assert words in result.stderr


def test_check_output_accepts_a_new_file(tmp_path):
    assert check_output(tmp_path / "new.json", "plan file") == tmp_path / "new.json"


def test_negative_seed_is_bad_input(tmp_path, monkeypatch):
    _never_plan(monkeypatch)
    mission = tmp_path / "m.yaml"
    mission.write_text(SMALL)
    result = run("plan", mission, "--seed", "-1", "-o", tmp_path / "p.json")
    assert result.exit_code == 2 and "must be an integer in 0..9223372036854775807" in result.stderr


def test_sigterm_cleans_up_and_exits_143(tmp_path):
    """A real process: SIGTERM while planning leaves no plan and no temp file, exit 143."""
    mission = tmp_path / "m.yaml"
    mission.write_text(SMALL)
    out = tmp_path / "p.json"
    env = {**os.environ, "STLPLAN_NO_CACHE": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-c", "from stlcg_cli.cli.app import main; main()", "plan",
         str(mission), "-o", str(out), "--inner-iterations", "200000"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path,
    )
    time.sleep(6.0)
    proc.send_signal(signal.SIGTERM)
    try:
        _, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail("the process did not stop after SIGTERM")
    assert proc.returncode == 143, err
    assert "Traceback" not in err
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".p.json")]


def test_broken_pipe_is_quiet(tmp_path):
    """`stlplan eval ... --at all | head -c 1`: far more output than a pipe buffers, so the
    writer meets a closed pipe: no traceback, exit 141 (128 + SIGPIPE), not exit 3."""
    trace = tmp_path / "t.csv"
    trace.write_text("x\n" + "\n".join(str(i % 7 - 3) for i in range(30000)) + "\n")
    script = (f"{sys.executable} -c 'from stlcg_cli.cli.app import main; main()' eval "
              f"'x > 0' --trace {trace} --dt 1 --at all | head -c 1; "
              "echo \"rc=${PIPESTATUS[0]}\" >&2")
    proc = subprocess.run(["bash", "-c", script], capture_output=True, text=True, timeout=120)
    assert "Traceback" not in proc.stderr and "BrokenPipe" not in proc.stderr, proc.stderr
    assert "rc=141" in proc.stderr, proc.stderr


# ---------------------------------------------------------------- outputs that are not files


def _plan_file(folder, mission_text=SMALL):
    import json

    from stlcg_cli.judging import SCHEMA_VERSION, mission_digest
    from stlcg_cli.mission.loader import parse_mission
    from stlcg_cli.mission.spaces import design_space

    space = design_space(parse_mission(mission_text, "m.yaml"))
    path = folder / "p.json"
    path.write_text(json.dumps({
        "schema_version": SCHEMA_VERSION,
        "mission": {"text": mission_text, "sha256": mission_digest(mission_text)},
        "theta": {k: v.tolist() for k, v in space.init.items()}}))
    return path


@pytest.mark.parametrize("kind", ["fifo", "device"])
@pytest.mark.parametrize("command", ["plan", "falsify", "certify", "simulate", "check"])
def test_an_output_that_is_a_device_or_fifo_is_refused_and_left_alone(tmp_path, monkeypatch,
                                                                       kind, command):
    _never_plan(monkeypatch)
    node = tmp_path / "node"
    if kind == "fifo":
        os.mkfifo(node)
    else:  # a private /dev/null, never the machine's own
        os.mknod(node, stat.S_IFCHR | 0o600, os.makedev(1, 3))
    mission = tmp_path / "m.yaml"
    mission.write_text(SMALL)
    plan = _plan_file(tmp_path)
    option = "--junit" if command == "check" else "-o"
    subject = plan if command in ("falsify", "certify") else mission
    result = run(command, subject, option, node)
    assert result.exit_code == 2, result.output
    assert "not a regular file" in result.stderr
    assert stat.S_IFMT(os.lstat(node).st_mode) == (stat.S_IFIFO if kind == "fifo"
                                                    else stat.S_IFCHR)


def _path_options():
    """Every command's file options and arguments, found from its signature: (command,
    outputs, inputs), where outputs are the options named output or junit."""
    import typing

    import typer

    from stlcg_cli.cli.app import app as the_app

    group = typer.main.get_command(the_app)
    found = []
    for name, command in group.commands.items():
        hints = typing.get_type_hints(command.callback, include_extras=True)
        # check's SPEC... are strings, which name files when they end in .yaml or start with @
        paths = [p for p in command.params
                 if "Path" in str(hints.get(p.name)) or (name, p.name) == ("check", "specs")]
        outputs = [p for p in paths if p.name in ("output", "junit")]
        inputs = [p for p in paths if p not in outputs]
        if outputs:
            found.append((name, outputs, inputs))
    return found


def _pairs():
    out = []
    for command, outputs, inputs in _path_options():
        for i, a in enumerate(outputs):
            for b in [*outputs[i + 1:], *inputs]:
                out.append((command, a.opts[0], b.opts[0] if b.opts[0].startswith("-")
                            else None))
    return out


def test_every_command_with_an_output_is_covered():
    commands = {c for c, _, _ in _pairs()}
    assert commands == {"check", "plan", "falsify", "verify", "certify", "simulate", "bench",
                        "plot"}


@pytest.mark.parametrize("command, output, other", _pairs())
def test_no_two_files_of_one_command_are_the_same_file(tmp_path, monkeypatch, command, output,
                                                        other):
    """Generically, from every command's signature: an output that is another output or an
    input of the same command is refused (exit 2) and the file is left as it was."""
    _never_plan(monkeypatch)
    mission = tmp_path / "m.yaml"
    mission.write_text(SMALL)
    plan = _plan_file(tmp_path)
    subject = plan if command in ("falsify", "verify", "certify", "plot") else mission
    if other is None:  # the output is the command's own argument
        shared, args = subject, [command, subject, output, subject]
    elif other in ("--output", "--junit"):  # two outputs
        shared = tmp_path / "report.out"
        args = [command, subject, output, shared, other, shared]
    else:  # an input option (--chi-file, --gain-from): the shared file is that input
        shared = tmp_path / "input.json"
        shared.write_text('[{"px": 0.0}]')
        args = [command, subject, output, shared, other, shared]
    before = shared.read_bytes() if shared.exists() else None
    listing = sorted(p.name for p in tmp_path.iterdir())
    result = run(*args)
    assert result.exit_code == 2, result.output
    assert any(words in result.stderr for words in ("same file", "also an input", "is a file")), \
        result.stderr
    assert (shared.read_bytes() if shared.exists() else None) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == listing
