"""The references cannot drift from the code: the CLI reference covers every command and option
of the Typer app, the mission-file reference every key of the JSON Schema (and the planner's
defaults), the API reference every public name; the README and CI agree on the commands."""

from __future__ import annotations

import inspect
import json
import re
from importlib import resources

import pytest

import stlcg_cli
from tests.docs.examples import DOCUMENTS, ROOT, cli_reference, figures

CLI_PAGE = ROOT / "docs" / "reference" / "cli.md"
MISSION_PAGE = ROOT / "docs" / "reference" / "mission-file.md"
API_PAGE = ROOT / "docs" / "reference" / "python-api.md"
README = ROOT / "README.md"

REFERENCE = cli_reference()
COMMANDS = REFERENCE.command_names()


def sections(text: str) -> dict[str, str]:
    """``## stlplan NAME`` section of the CLI page -> its text."""
    parts = re.split(r"^## stlplan ([a-z-]+)\s*$", text, flags=re.M)
    return dict(zip(parts[1::2], parts[2::2], strict=True))


def test_the_cli_reference_has_a_section_and_a_table_for_every_command():
    found = sections(CLI_PAGE.read_text(encoding="utf-8"))
    assert list(found) == COMMANDS
    for name, text in found.items():
        assert f"<!-- cli: {name} -->" in text, f"stlplan {name}: no option table marker"


@pytest.mark.parametrize("name", COMMANDS)
def test_the_generated_table_lists_every_option(name):
    table = REFERENCE.render_command(name)
    for option in REFERENCE.option_names(name):
        assert f"`{option}`" in table, f"stlplan {name}: {option} missing from its table"
    for param in REFERENCE.command(name).params:
        assert param.help, f"stlplan {name}: {param.name} has no help text"
        assert " ".join(param.help.split()) in table.replace("\\|", "|"), param.name


@pytest.mark.parametrize("name", COMMANDS)
def test_the_prose_names_only_options_that_exist(name):
    text = sections(CLI_PAGE.read_text(encoding="utf-8"))[name]
    known = REFERENCE.option_names(name)
    for option in re.findall(r"(?<![\w-])--[a-z][a-z-]*", text):
        assert option in known, f"stlplan {name}'s section names {option}, which it lacks"


def test_an_unknown_command_marker_fails_the_build():
    with pytest.raises(KeyError, match="no command"):
        REFERENCE.render("<!-- cli: plna -->")


def test_the_readme_lists_every_command():
    listed = re.findall(r"^\| `stlplan ([a-z-]+)` \|", README.read_text(encoding="utf-8"), re.M)
    assert listed == COMMANDS


# ------------------------------------------------------------------------- mission files


def schema_paths() -> dict[str, bool]:
    """Every key path of the mission schema (NAME for a free name) -> whether it has keys
    below it."""
    schema = json.loads(resources.files("stlcg_cli").joinpath(
        "schemas/mission.schema.json").read_text(encoding="utf-8"))
    found: dict[str, bool] = {}

    def resolve(node: dict) -> dict:
        while "$ref" in node:  # a JSON pointer into this schema: #/$defs/x, #/properties/y
            target = schema
            for part in node["$ref"].removeprefix("#/").split("/"):
                target = target[part]
            node = target
        return node

    def walk(node: dict, path: str) -> None:
        node = resolve(node)
        for key, child in node.get("properties", {}).items():
            full = f"{path}.{key}" if path else key
            found[full] = False
            if path:
                found[path] = True
            walk(child, full)
        extra = node.get("additionalProperties")
        if isinstance(extra, dict) and resolve(extra).get("properties"):
            found[path] = True
            walk(extra, f"{path}.NAME")
        for option in node.get("oneOf", []) + node.get("anyOf", []):
            if isinstance(option, dict):
                walk(option, path)

    walk(schema, "")
    return found


def documented_keys() -> dict[str, str]:
    """Key -> default cell of the mission-file reference's table."""
    rows = {}
    for line in MISSION_PAGE.read_text(encoding="utf-8").splitlines():
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
        if len(cells) == 4 and re.fullmatch(r"`[a-zA-Z_.]+`", cells[0]):
            rows[cells[0].strip("`")] = cells[2]
    return rows


def test_the_mission_reference_documents_every_key_of_the_schema():
    paths = schema_paths()
    documented = documented_keys()
    missing = [p for p, has_children in paths.items() if not has_children and p not in documented]
    assert not missing, f"keys of the schema missing from {MISSION_PAGE.name}: {missing}"
    unknown = [k for k in documented if k not in paths]
    assert not unknown, f"keys in {MISSION_PAGE.name} that the schema does not know: {unknown}"


def test_the_mission_reference_gives_the_planner_defaults():
    defaults = stlcg_cli.PlannerSettings()
    seed = inspect.signature(stlcg_cli.plan).parameters["seed"].default
    for key, cell in documented_keys().items():
        if key.startswith("planner."):
            name = key.split(".", 1)[1]
            value = seed if name == "seed" else getattr(defaults, name)
            shown = {True: "true", False: "false"}.get(value, value) if isinstance(
                value, bool) else (f"{value:g}" if isinstance(value, float) else str(value))
            assert cell == f"`{shown}`", f"{key}: the page says {cell}, the planner {shown}"


# ------------------------------------------------------------------------------ the API


def test_the_api_reference_documents_every_public_name():
    documented = re.findall(r"^::: stlcg_cli\.(\w+)\s*$", API_PAGE.read_text(encoding="utf-8"),
                            re.M)
    assert len(documented) == len(set(documented)), "a name documented twice"
    assert set(documented) == set(stlcg_cli.__all__) - {"__version__"}


# ---------------------------------------------------------------------- README and CI


def test_ci_runs_the_readme_install_and_test_commands_and_builds_the_site():
    readme = README.read_text(encoding="utf-8")
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert 'pip install -e ".[dev]"' in readme and 'pip install -e ".[dev]"' in ci
    assert re.search(r"^pytest -q\b", readme, re.M)
    assert re.search(r"^python -m pytest -q$", ci, re.M)
    assert re.search(r"^python -m mkdocs build --strict\b", ci, re.M)


def test_the_readme_is_a_landing_page():
    assert len(README.read_text(encoding="utf-8").splitlines()) <= 200


#: Development history belongs in git log and CHANGELOG.md, not in the user's documents.
DIARY = re.compile(r"this session|tried and dropped|earlier session|this morning|"
                   r"\bcommit [0-9a-f]{7,}\b|\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*\d)[0-9a-f]{7,40}\b")


@pytest.mark.parametrize("path", DOCUMENTS, ids=[p.relative_to(ROOT).as_posix() for p in DOCUMENTS])
def test_the_documents_hold_no_development_diary(path):
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        assert not DIARY.search(line.lower()), f"{path.name}:{number}: {line.strip()}"


def test_the_figures_are_drawn_from_files_that_exist():
    for figure in figures().FIGURES:
        source = figure.mission or figure.results
        assert (ROOT / source).exists(), source
        assert figure.uri.startswith("images/") and figure.uri.endswith(".png")
