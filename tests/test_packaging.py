"""The wheel: it ships the grammar, and its console script works outside the source tree."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env.update(PIP_DISABLE_PIP_VERSION_CHECK="1", PIP_NO_INPUT="1", STLPLAN_NO_CACHE="1")
    return env


def _run(
    cmd: list[str], *, cwd: Path, timeout: float, extra_env: dict[str, str] | None = None
) -> subprocess.CompletedProcess:
    env = {**_env(), **(extra_env or {})}
    try:
        proc = subprocess.run(
            cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"timed out after {timeout} s: {' '.join(map(str, cmd))}")
    assert proc.returncode == 0, f"{' '.join(map(str, cmd))}\n{proc.stdout}\n{proc.stderr}"
    return proc


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    # build isolation fetches hatchling from the package index
    _run(
        [sys.executable, "-m", "pip", "wheel", str(REPO), "--no-deps", "-q", "-w", str(out)],
        cwd=REPO,
        timeout=120,
    )
    wheels = list(out.glob("stlplan-*.whl"))
    assert len(wheels) == 1, list(out.iterdir())
    return wheels[0]


def test_wheel_contains_the_grammar_and_entry_point(wheel):
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
        assert "stlcg_cli/grammars/stl.lark" in names
        assert "stlcg_cli/schemas/mission.schema.json" in names
        assert "stlcg_cli/schemas/plan.schema.json" in names
        grammar = (REPO / "grammars" / "stl.lark").read_bytes()
        assert zf.read("stlcg_cli/grammars/stl.lark") == grammar
        assert "stlcg_cli/stl/parser.py" in names
        assert "stlcg_cli/cli/app.py" in names
        assert "stlcg_cli/py.typed" in names  # PEP 561: the annotations are for users too
        metadata = zf.read(next(n for n in names if n.endswith(".dist-info/METADATA")))
        from stlcg_cli import __version__

        assert f"Version: {__version__}\n".encode() in metadata  # one version, in __init__
        entry_points = next(n for n in names if n.endswith(".dist-info/entry_points.txt"))
        assert "stlplan = stlcg_cli.cli.app:main" in zf.read(entry_points).decode()
        # tests and benchmarks stay out of the wheel
        assert not any(n.startswith(("tests/", "benchmarks/")) for n in names)


def test_installed_wheel_runs_outside_the_source_tree(wheel, tmp_path):
    # Install the wheel alone into its own folder and put that folder first on the path: it
    # shadows the editable checkout, and its dependencies come from the running interpreter's
    # environment. Unlike a --system-site-packages venv this works the same from a system
    # interpreter and from inside a virtualenv (whose base interpreter lacks the dependencies).
    target = tmp_path / "site"
    _run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "--no-compile", "-q",
         "--target", str(target), str(wheel)],
        cwd=tmp_path,
        timeout=120,
    )
    env = {"PYTHONPATH": str(target)}
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()

    # the installed copy shadows the editable checkout, and reads its grammar from package data
    where = _run(
        [sys.executable, "-c", "import stlcg_cli; print(stlcg_cli.__file__)"],
        cwd=elsewhere,
        timeout=30,
        extra_env=env,
    ).stdout.strip()
    assert Path(where).resolve().is_relative_to(target.resolve()), where

    script = target / "bin" / "stlplan"
    assert script.is_file(), sorted(p.name for p in target.iterdir())
    proc = _run([sys.executable, str(script), "check", "F x > 0"], cwd=elsewhere, timeout=30,
                extra_env=env)
    assert proc.stdout.splitlines() == [
        "F x > 0",
        "signals: x",
        "horizon: unbounded into the future, 0 s into the past",
    ]
    assert proc.stderr == ""
