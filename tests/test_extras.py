"""The [all] extra installs every optional feature, and no tool; [dev] holds what [docs] names.

[dev] and [docs] are tool extras (the checkers and tests; the documentation site), the others
optional features of the package."""

from __future__ import annotations

import re
from pathlib import Path

import tomllib
from packaging.requirements import Requirement

PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"


def requirement_name(spec: str) -> str:
    """The normalised distribution name of a requirement string ('highspy>=1.16' -> 'highspy')."""
    name = re.match(r"\s*([A-Za-z0-9][A-Za-z0-9._-]*)", spec).group(1)
    return re.sub(r"[-_.]+", "-", name).lower()


def extras() -> dict[str, list[str]]:
    data = tomllib.loads(PYPROJECT.read_text(encoding="utf-8"))
    return data["project"]["optional-dependencies"]


TOOLS = ("all", "dev", "docs")  # extras that are not one optional feature


def test_all_is_the_union_of_the_feature_extras():
    table = extras()
    features = {k: v for k, v in table.items() if k not in TOOLS}
    assert features, "there should be optional features"
    union = {requirement_name(r) for reqs in features.values() for r in reqs}
    assert {requirement_name(r) for r in table["all"]} == union


def test_all_pins_each_feature_like_its_own_extra():
    table = extras()
    pinned = {r.replace(" ", "") for k, v in table.items() if k not in TOOLS for r in v}
    assert {r.replace(" ", "") for r in table["all"]} == pinned


def test_all_holds_no_dev_tool():
    dev_only = {requirement_name(r) for r in extras()["dev"]} - {
        requirement_name(r) for k, v in extras().items() if k not in TOOLS for r in v
    }
    assert "pytest" in dev_only and "ruff" in dev_only
    assert not dev_only & {requirement_name(r) for r in extras()["all"]}


def test_dev_pins_every_docs_tool_inside_the_docs_range():
    """CI builds the site from [dev]; what it builds with must satisfy what [docs] promises."""
    dev = {requirement_name(r): Requirement(r) for r in extras()["dev"]}
    docs = [Requirement(r) for r in extras()["docs"]]
    assert {"mkdocs", "mkdocs-material", "mkdocstrings", "mkdocstrings-python"} <= {
        requirement_name(str(r)) for r in docs}
    for wanted in docs:
        pinned = dev.get(requirement_name(str(wanted)))
        assert pinned is not None, f"{wanted.name} is in [docs] but not in [dev]"
        (spec,) = pinned.specifier
        assert spec.operator == "==", f"[dev] should pin {pinned}"
        assert wanted.specifier.contains(spec.version), f"[dev] {pinned} is outside {wanted}"
