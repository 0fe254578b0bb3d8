"""Input files within limits, output files written atomically and only over regular files."""

from __future__ import annotations

import json
import os
import stat

import pytest

from stlcg_cli.errors import SpecError
from stlcg_cli.io import (
    check_output,
    check_output_folder,
    parse_json,
    read_text_file,
    write_atomic,
)


def _device(path):
    """A private character device with /dev/null's numbers, in a temporary folder (as root):
    never the machine's own /dev/null."""
    os.mknod(path, stat.S_IFCHR | 0o600, os.makedev(1, 3))
    return path


@pytest.fixture(params=["fifo", "device", "socket"])
def special(request, tmp_path):
    path = tmp_path / f"node-{request.param}"
    if request.param == "fifo":
        os.mkfifo(path)
    elif request.param == "device":
        _device(path)
    else:
        import socket

        sock = socket.socket(socket.AF_UNIX)
        sock.bind(str(path))
        request.addfinalizer(sock.close)
    return path


def _kind(path):
    mode = os.lstat(path).st_mode
    return stat.S_IFMT(mode)


def test_check_output_refuses_what_is_not_a_regular_file(special):
    kind = _kind(special)
    with pytest.raises(SpecError, match="not a regular file"):
        check_output(special, "report")
    assert _kind(special) == kind


def test_write_atomic_never_renames_over_a_special_file(special):
    kind = _kind(special)
    with pytest.raises(SpecError, match="not a regular file"):
        write_atomic(special, "{}\n")
    assert _kind(special) == kind  # still the node, not a regular file
    assert [p.name for p in special.parent.iterdir()] == [special.name]  # no temporary left


def test_a_link_to_a_special_file_is_refused_up_front_and_never_followed(special, tmp_path):
    link = tmp_path / "link"
    link.symlink_to(special)
    with pytest.raises(SpecError, match="not a regular file"):
        check_output(link, "report")
    write_atomic(link, "x\n")  # the rename replaces the link itself, not the node
    assert link.read_text() == "x\n" and not link.is_symlink()
    assert not stat.S_ISREG(os.lstat(special).st_mode)


def test_write_atomic_refuses_a_folder_and_writes_a_regular_file(tmp_path):
    with pytest.raises(SpecError, match="folder"):
        write_atomic(tmp_path, "x")
    target = tmp_path / "out.json"
    target.write_text("old")
    write_atomic(target, "new\ud800\n")  # a lone surrogate is escaped, not an error
    assert target.read_text() == "new\\ud800\n"


def test_two_outputs_of_one_command_may_not_be_one_file(tmp_path):
    report = tmp_path / "r.json"
    with pytest.raises(SpecError, match="same file"):
        check_output(report, "report", others={"--junit": tmp_path / "." / "r.json"})
    report.write_text("{}")
    (tmp_path / "hard").hardlink_to(report)
    (tmp_path / "soft").symlink_to(report)
    for other in ("hard", "soft"):
        with pytest.raises(SpecError, match="same file"):
            check_output(report, "report", option="--output",
                         others={"--junit": tmp_path / other})
    assert check_output(report, "report", others={"--junit": tmp_path / "j.xml",
                                                  "--other": None}) == report


def test_check_output_folder(tmp_path):
    assert check_output_folder(tmp_path / "new" / "deeper", "results") == \
        tmp_path / "new" / "deeper"
    afile = tmp_path / "afile"
    afile.write_text("")
    with pytest.raises(SpecError, match="is a file"):
        check_output_folder(afile, "results")
    with pytest.raises(SpecError, match="is a file, not a folder"):
        check_output_folder(afile / "sub", "results")


@pytest.mark.parametrize("depth", [2_000, 100_000])
def test_json_nested_too_deep_is_bad_input(depth):
    with pytest.raises(SpecError, match="too deeply"):
        parse_json("[" * depth + "]" * depth, "p.json", "plan file")
    with pytest.raises(SpecError, match="too deeply"):
        parse_json('{"a":' * depth + "1" + "}" * depth, "p.json", "plan file")


def test_parse_json_locates_malformed_json():
    with pytest.raises(SpecError, match=r"p.json:2:1: not a valid chi file"):
        parse_json('[1,\n}', "p.json", "chi file")
    assert parse_json(json.dumps({"a": [1]}), "p", "x") == {"a": [1]}


def test_read_text_file_can_refuse_a_link_and_refuses_special_files(tmp_path, special):
    real = tmp_path / "real.jsonl"
    real.write_text("row\n")
    link = tmp_path / "results.jsonl"
    link.symlink_to(real)
    assert read_text_file(link, "results file") == "row\n"
    with pytest.raises(SpecError, match="symbolic link"):
        read_text_file(link, "results file", follow_links=False)
    with pytest.raises(SpecError, match="not a regular file"):
        read_text_file(special, "results file")
