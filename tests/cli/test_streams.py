"""Standard streams in a real process: closed, full, broken or unable to encode a character.

Every case is a fresh ``stlplan`` process (the streams are the process's own), on ``check``
or ``--help``, which never import JAX, so each costs about a second.
"""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
import xml.etree.ElementTree as ET

from tests.helpers import SMALL

STLPLAN = [sys.executable, "-c", "from stlcg_cli.cli.app import main; main()"]


def _sh(script: str, cwd, **env: str) -> subprocess.CompletedProcess[str]:
    """Run a shell line with ``$STLPLAN`` standing for the command."""
    command = " ".join(f"'{part}'" for part in STLPLAN)
    return subprocess.run(["bash", "-c", script.replace("$STLPLAN", command)], cwd=cwd,
                          capture_output=True, text=True, timeout=120,
                          env={**os.environ, "STLPLAN_NO_CACHE": "1", **env})


def test_help_into_a_closed_pipe_exits_141_quietly(tmp_path):
    proc = _sh('$STLPLAN --help | head -c 1 > /dev/null; echo "rc=${PIPESTATUS[0]}" >&2',
               tmp_path)
    assert "rc=141" in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr and "Exception ignored" not in proc.stderr


def test_help_onto_a_full_device_is_a_message_not_a_traceback(tmp_path):
    full = tmp_path / "full"  # a private /dev/full (1, 7): writes fail with ENOSPC
    os.mknod(full, stat.S_IFCHR | 0o600, os.makedev(1, 7))
    for line in ("$STLPLAN --help > full", "$STLPLAN check m.yaml > full"):
        (tmp_path / "m.yaml").write_text(SMALL)
        proc = _sh(line, tmp_path)
        assert proc.returncode == 3, (line, proc.stderr)
        assert "cannot write" in proc.stderr and "No space left" in proc.stderr
        assert "Traceback" not in proc.stderr and "Exception ignored" not in proc.stderr
        assert "STLPLAN_DEBUG" not in proc.stderr  # not reported as a bug


def test_with_stderr_closed_errors_never_reach_stdout(tmp_path):
    (tmp_path / "m.yaml").write_text(SMALL)
    (tmp_path / "bad.yaml").write_text("name: [unclosed\n")
    proc = _sh("$STLPLAN check m.yaml bad.yaml missing.yaml --json 2>&-", tmp_path)
    assert proc.returncode == 2
    documents = json.loads(proc.stdout)  # only the JSON: no "error: ..." lines in it
    assert [d["name"] for d in documents] == ["small-reach"]


def test_a_closed_descriptor_is_never_reused_for_an_output_file(tmp_path):
    probe = ("import os; os.close(2)\n"
             "from stlcg_cli.cli.exits import standard_streams; standard_streams()\n"
             "fd = os.open('f', os.O_WRONLY | os.O_CREAT); print(fd)\n")
    proc = subprocess.run([sys.executable, "-c", probe], cwd=tmp_path, capture_output=True,
                          text=True, timeout=60)
    assert int(proc.stdout) > 2


def test_a_name_the_terminal_cannot_encode_is_escaped(tmp_path):
    (tmp_path / "m.yaml").write_text(SMALL.replace("name: small-reach", "name: é-mission"),
                                     encoding="utf-8")
    proc = _sh("$STLPLAN check m.yaml", tmp_path, PYTHONIOENCODING="ascii")
    assert proc.returncode == 0, proc.stderr
    assert "mission '\\xe9-mission' is valid" in proc.stdout
    assert "Traceback" not in proc.stderr


def test_a_lone_surrogate_is_escaped_and_the_junit_report_written(tmp_path):
    """A file name that is not UTF-8 reaches Python as a lone surrogate (\\udcff); it prints
    as an escape and the JUnit report holds U+FFFD. A YAML escape of a lone surrogate is no
    character: libyaml refuses it, located (exit 2, not 3)."""
    name = os.fsdecode(b"m\xff.yaml")
    (tmp_path / name).write_text(SMALL)
    proc = _sh("$STLPLAN check $'m\\xff.yaml' --junit r.xml --github", tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "m\\udcff.yaml: mission 'small-reach' is valid" in proc.stdout
    suites = ET.parse(tmp_path / "r.xml").getroot()
    assert suites.find("testsuite").get("name") == "check m\ufffd.yaml"
    (tmp_path / "s.yaml").write_text(SMALL.replace("name: small-reach", 'name: "a\\ud800b"'))
    proc = _sh("$STLPLAN check s.yaml --junit r.xml", tmp_path)
    assert proc.returncode == 2 and "s.yaml:2:" in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr
    ET.parse(tmp_path / "r.xml")
