"""The layering rules, checked on the source: a pure core under a thin CLI shell.

Only ``stlcg_cli/cli/`` imports typer, rich or ``stlcg_cli.cli``; no module imports another
package's private names (``from ..stl.compile import _Compiler``), so each package's public
surface is what others may use.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "stlcg_cli"
SHELL_ONLY = ("typer", "rich", "stlcg_cli.cli")


def modules() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def absolute(path: Path, node: ast.ImportFrom) -> str:
    """The absolute module name an ImportFrom refers to."""
    if not node.level:
        return node.module or ""
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    base = parts[: len(parts) - node.level]
    return ".".join(base + ([node.module] if node.module else []))


def imports(path: Path) -> list[tuple[str, list[str], int]]:
    """(module, names imported from it, line) for every import in a file."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out.extend((a.name, [], node.lineno) for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            out.append((absolute(path, node), [a.name for a in node.names], node.lineno))
    return out


def test_the_package_has_modules():
    assert len(modules()) > 50


def test_only_the_cli_imports_the_shell():
    shell = PACKAGE / "cli"
    bad = [
        f"{p.relative_to(PACKAGE)}:{line}: {mod}"
        for p in modules() if shell not in p.parents
        for mod, names, line in imports(p)
        if any(mod == s or mod.startswith(s + ".") for s in SHELL_ONLY)
        or (mod == "stlcg_cli" and "cli" in names)
    ]
    assert not bad, bad


def test_no_private_names_cross_packages():
    bad = []
    for p in modules():
        own = ".".join(p.relative_to(PACKAGE.parent).parts[:-1])
        for mod, names, line in imports(p):
            if not mod.startswith("stlcg_cli"):
                continue
            private = [n for n in names if n.startswith("_") and n != "__version__"]
            same_package = mod == own or mod.startswith(own + ".")
            if private and not same_package:
                bad.append(f"{p.relative_to(PACKAGE)}:{line}: {mod} {private}")
    assert not bad, bad


def test_commands_do_not_import_each_other():
    """CLI commands share helpers through cli/_common.py, never through another command."""
    bad = [
        f"{p.name}:{line}: {mod}"
        for p in (PACKAGE / "cli").glob("*_cmd.py")
        for mod, _, line in imports(p)
        if mod.startswith("stlcg_cli.cli.") and mod.endswith("_cmd")
    ]
    assert not bad, bad


def test_test_modules_do_not_import_each_other():
    """Shared test code lives in tests/helpers.py (and helper modules such as reference.py)."""
    tests = Path(__file__).resolve().parent
    bad = [
        f"{p.relative_to(tests)}:{line}: {mod}"
        for p in sorted(tests.rglob("test_*.py"))
        for mod, _, line in imports(p)
        if mod.startswith("tests.") and mod.rsplit(".", 1)[-1].startswith("test_")
    ]
    assert not bad, bad
