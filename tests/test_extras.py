"""The [all] extra installs every optional feature, and no dev tool."""

from __future__ import annotations

import re
from pathlib import Path

import tomllib

PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"


def requirement_name(spec: str) -> str:
    """The normalised distribution name of a requirement string ('highspy>=1.16' -> 'highspy')."""
    name = re.match(r"\s*([A-Za-z0-9][A-Za-z0-9._-]*)", spec).group(1)
    return re.sub(r"[-_.]+", "-", name).lower()


def extras() -> dict[str, list[str]]:
    data = tomllib.loads(PYPROJECT.read_text(encoding="utf-8"))
    return data["project"]["optional-dependencies"]


def test_all_is_the_union_of_the_feature_extras():
    table = extras()
    features = {k: v for k, v in table.items() if k not in ("all", "dev")}
    assert features, "there should be optional features"
    union = {requirement_name(r) for reqs in features.values() for r in reqs}
    assert {requirement_name(r) for r in table["all"]} == union


def test_all_pins_each_feature_like_its_own_extra():
    table = extras()
    pinned = {r.replace(" ", "") for k, v in table.items() if k not in ("all", "dev") for r in v}
    assert {r.replace(" ", "") for r in table["all"]} == pinned


def test_all_holds_no_dev_tool():
    dev_only = {requirement_name(r) for r in extras()["dev"]} - {
        requirement_name(r) for k, v in extras().items() if k not in ("all", "dev") for r in v
    }
    assert "pytest" in dev_only and "ruff" in dev_only
    assert not dev_only & {requirement_name(r) for r in extras()["all"]}
