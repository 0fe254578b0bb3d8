"""Every size a user controls has a limit, refused with exit 2 before any work starts."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from typer.testing import CliRunner

from stlcg_cli.bench.trials import parse_seeds
from stlcg_cli.cli.app import app
from stlcg_cli.errors import SpecError
from stlcg_cli.io import read_text_file
from stlcg_cli.limits import COUNTS, FILE_BYTES, HORIZON_STEPS, check_batch, clip_quote
from stlcg_cli.mission.loader import parse_mission

REPO = Path(__file__).resolve().parents[1]
MISSION = (REPO / "specs" / "satellite-mission-1.yaml").read_text()


def run(*args):
    result = CliRunner().invoke(app, [str(a) for a in args])
    assert "Traceback" not in result.output, result.output
    return result


@pytest.mark.parametrize(
    "old, new, words",
    [
        ("horizon: 200.0", "horizon: 2.0e9", "above the limit of 100,000"),
        ("max_rounds: 10", "max_rounds: 100000000", "above the limit of 1,000"),
        ("initial_examples: 8", "initial_examples: " + "9" * 5001, "at most 64"),
        ("initial_examples: 8", "initial_examples: 1e26", "must be an integer"),
        ("mass: 500.0", "mass: 0", "must be positive"),
        ("mass: 500.0", "mass: -500.0", "must be positive"),
    ],
)
def test_mission_sizes_and_domains_are_located_errors(old, new, words):
    assert old in MISSION
    with pytest.raises(SpecError) as info:
        parse_mission(MISSION.replace(old, new), "m.yaml")
    err = info.value
    assert words in err.message and err.line is not None and err.column is not None
    assert len(str(err)) < 1000  # the 5001-digit number is not echoed whole


def test_horizon_limit_is_the_stated_one():
    assert HORIZON_STEPS == 100_000
    text = MISSION.replace("horizon: 200.0", f"horizon: {2.0 * HORIZON_STEPS}")
    parse_mission(text.replace("knot_every: 1", "knot_every: 1"), "m.yaml")  # at the limit: ok


def test_long_tokens_are_clipped_in_messages():
    token = "q" * 1_000_000
    text = MISSION.replace('reach: "F (r <= 0.1)"', f'reach: "F ({token} <= 0.1)"')
    with pytest.raises(SpecError) as info:
        parse_mission(text, "m.yaml")
    assert len(str(info.value)) < 3000
    assert clip_quote("x" * 500).endswith("(420 more characters)")


@pytest.mark.parametrize("path", ["/dev/zero", "/dev/urandom"])
def test_devices_are_refused_unread(path):
    if not os.path.exists(path):
        pytest.skip(f"{path} does not exist here")
    with pytest.raises(SpecError, match="not a regular file"):
        read_text_file(path, "trace file")


def test_oversized_files_are_refused_before_reading(tmp_path):
    big = tmp_path / "big.yaml"
    with big.open("wb") as handle:  # sparse: no disk used
        handle.truncate(FILE_BYTES["mission file"] + 1)
    with pytest.raises(SpecError, match="above the limit"):
        read_text_file(big, "mission file")
    result = run("check", big)
    assert result.exit_code == 2


def test_symlink_to_a_device_is_refused(tmp_path):
    link = tmp_path / "plan.json"
    link.symlink_to("/dev/urandom")
    result = run("falsify", link)
    assert result.exit_code == 2 and "not a regular file" in result.stderr


@pytest.mark.parametrize(
    "args, words",
    [
        (["--samples", "1000000000000"], "above the limit"),
        (["--seed", "-1"], "must be an integer in 0..9223372036854775807"),
    ],
)
def test_verify_counts(args, words, tmp_path):
    result = run("verify", tmp_path / "missing.json", *args)
    assert result.exit_code == 2 and words in result.stderr


@pytest.mark.parametrize("option", ["--budget", "--restarts", "--iterations"])
def test_falsify_counts(option, tmp_path):
    result = run("falsify", tmp_path / "missing.json", option, "1000000000000")
    assert result.exit_code == 2 and "above the limit" in result.stderr


def test_certify_and_bench_counts(tmp_path):
    result = run("certify", tmp_path / "missing.json", "--max-boxes", "1000000000000")
    assert result.exit_code == 2 and "above the limit" in result.stderr
    result = run("bench", REPO / "specs" / "satellite-mission-1.yaml", "--workers", "100000",
                 "-o", tmp_path / "b")
    assert result.exit_code == 2 and "above the limit" in result.stderr
    with pytest.raises(SpecError, match="more than 100,000 seeds"):
        parse_seeds("0-1000000000000")


def test_batch_memory_limit():
    check_batch(1000, 101, 12, "verify")
    with pytest.raises(SpecError, match="GiB"):
        check_batch(COUNTS["samples"], 100_001, 12, "verify")


@pytest.mark.parametrize("dt", ["1.0e-320", "5e-324", "1e-300"])
def test_a_subnormal_or_tiny_dt_is_a_located_limit_not_an_overflow(dt):
    text = MISSION.replace("dt: 2.0", f"dt: {dt}") if "dt: 2.0" in MISSION else None
    assert text is not None
    with pytest.raises(SpecError) as info:
        parse_mission(text, "m.yaml")
    assert "above the limit of 100,000" in info.value.message and info.value.line


def _never_start(monkeypatch):
    import stlcg_cli.judging as judge
    import stlcg_cli.judging as verify
    import stlcg_cli.planning as planner

    def boom(*args, **kwargs):
        raise AssertionError("the work started")

    for module, name in ((planner, "plan"), (verify, "verify_plan"), (judge, "falsify_plan")):
        monkeypatch.setattr(module, name, boom)


@pytest.mark.parametrize("command, option, value", [
    ("plan", "--seed", str(2**63)),
    ("plan", "--seed", "-1"),
    ("verify", "--seed", str(2**64)),
    ("falsify", "--seed", str(2**63)),
    ("certify", "--seed", str(2**64)),
    ("plan", "--tolerance", "nan"),
    ("plan", "--tolerance", "inf"),
    ("plan", "--tolerance", "-0.5"),
])
def test_documented_option_limits_are_enforced(tmp_path, monkeypatch, command, option, value):
    _never_start(monkeypatch)
    import json

    from stlcg_cli.judging import SCHEMA_VERSION, mission_digest
    from stlcg_cli.mission.spaces import design_space

    mission = tmp_path / "m.yaml"
    mission.write_text(MISSION)
    space = design_space(parse_mission(MISSION, "m.yaml"))
    plan = tmp_path / "p.json"
    plan.write_text(json.dumps({"schema_version": SCHEMA_VERSION,
                                "mission": {"text": MISSION, "sha256": mission_digest(MISSION)},
                                "theta": {k: v.tolist() for k, v in space.init.items()}}))
    subject = mission if command == "plan" else plan
    result = run(command, subject, option, value, *(["-o", tmp_path / "o.json"]
                                                    if command == "plan" else []))
    assert result.exit_code == 2, result.output
    assert option in result.output and "must be" in result.output
