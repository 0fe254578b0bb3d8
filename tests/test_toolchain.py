"""The tools that judge the code are pinned, once, and the pre-commit hooks use the same pins."""

from __future__ import annotations

import re
from importlib import metadata
from pathlib import Path

import tomllib
import yaml

ROOT = Path(__file__).resolve().parents[1]
#: Distributions whose version decides the lint, type or documentation verdict: the checkers,
#: the stubs they read, mypy's own parser and runtime, and what `mkdocs build --strict` runs.
JUDGES = ("ruff", "mypy", "ast-serialize", "librt", "types-pyyaml", "mkdocs", "mkdocs-material",
          "mkdocstrings", "mkdocstrings-python", "griffelib", "pymdown-extensions")


def normalise(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def split(spec: str) -> tuple[str, str]:
    """('ruff', '==0.17.8') from 'ruff==0.17.8'; the operator and version stay together."""
    match = re.match(r"\s*([A-Za-z0-9][A-Za-z0-9._-]*)\s*(.*)$", spec)
    assert match is not None, spec
    return normalise(match.group(1)), match.group(2).split(";")[0].strip()


def project() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]


def dev_pins() -> dict[str, str]:
    return dict(split(r) for r in project()["optional-dependencies"]["dev"])


def test_every_judge_is_pinned_exactly():
    pins = dev_pins()
    for name in JUDGES:
        assert name in pins, f"{name} is missing from [dev]"
        assert re.fullmatch(r"==[0-9][0-9A-Za-z.]*", pins[name]), f"{name}{pins[name]} is not exact"


def test_no_other_type_stub_is_left_unpinned():
    for name, constraint in dev_pins().items():
        if name.startswith("types-") or name.endswith("-stubs"):
            assert constraint.startswith("=="), f"stub package {name}{constraint} is not pinned"


def test_runtime_dependencies_stay_ranges():
    """A library must not pin its users: no == among the runtime or feature requirements."""
    table = project()
    runtime = list(table["dependencies"])
    runtime += [r for k, v in table["optional-dependencies"].items() if k != "dev" for r in v]
    assert runtime
    for spec in runtime:
        assert "==" not in split(spec)[1], f"runtime requirement {spec!r} is pinned"


def hooks() -> dict[str, dict]:
    config = yaml.safe_load((ROOT / ".pre-commit-config.yaml").read_text(encoding="utf-8"))
    return {h["id"]: h for repo in config["repos"] for h in repo["hooks"]}


def test_pre_commit_runs_the_pinned_ruff():
    ruff = hooks()["ruff"]
    deps = dict(split(d) for d in ruff["additional_dependencies"])
    assert deps == {"ruff": dev_pins()["ruff"]}


def test_pre_commit_runs_mypy_from_the_dev_venv_with_the_project_config():
    mypy = hooks()["mypy"]
    # system: the venv's pinned mypy, which sees the project's dependencies; no file list, so
    # [tool.mypy] files decides what is checked, as in CI
    assert mypy["language"] == "system"
    assert mypy["entry"] == "python -m mypy"
    assert mypy["pass_filenames"] is False


def test_pre_commit_checks_mission_files_like_the_published_hook():
    local = hooks()["stlplan-check"]
    published = yaml.safe_load((ROOT / ".pre-commit-hooks.yaml").read_text(encoding="utf-8"))
    (offered,) = [h for h in published if h["id"] == "stlplan-check"]
    for key in ("entry", "files", "types", "pass_filenames"):
        assert local[key] == offered[key], key


def test_the_installed_judges_are_the_pinned_ones():
    """The verdict seen here is the pinned one (a stale venv fails here, not in review)."""
    for name in JUDGES:
        installed = metadata.version(name)
        assert dev_pins()[name] == f"=={installed}", f"{name} {installed} installed"
