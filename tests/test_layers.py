"""The layering rules, checked on the source: a pure core under a thin CLI shell.

Every package has a rank (``RANKS``) and imports only from packages of a lower rank or its
own, lazy imports inside functions included, so the package graph has no cycle. Only
``stlcg_cli/cli/`` imports typer, rich or ``stlcg_cli.cli``; no module imports another
package's private names (``from ..stl.compile import _Compiler``) or private modules
(``from ..mip._build import solve_mip``): each package's face (its ``__init__.py``) is what
others may use.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "stlcg_cli"
SHELL_ONLY = ("typer", "rich", "stlcg_cli.cli")

#: The layers, lowest first: a package may import only from its own rank or below. The
#: top-level modules (errors, io, limits, verdicts, arrays, jaxsetup, lowerings, traces,
#: resampling) are rank 0 with the package's face at the top.
RANKS = {
    "": 0,  # stlcg_cli's own modules
    "stl": 1,
    "dynamics": 2,
    "mission": 3,
    "reports": 3,
    "problem": 4,
    "mip": 5,
    "certify": 5,
    "search": 6,
    "planning": 7,
    "judging": 8,
    "usecases": 9,
    "bench": 9,
    "plots": 10,
    "cli": 11,
}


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


def package_of(module: str) -> str | None:
    """The subpackage a stlcg_cli module belongs to ("" for the top level), else None."""
    parts = module.split(".")
    if parts[0] != "stlcg_cli":
        return None
    if len(parts) == 1:
        return "__face__"
    if (PACKAGE / parts[1]).is_dir():
        return parts[1]
    return ""


def test_every_package_has_a_rank():
    packages = {p.name for p in PACKAGE.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    assert packages <= set(RANKS), sorted(packages - set(RANKS))


def test_imports_point_down_the_ranks():
    bad = []
    for p in modules():
        own = package_of(".".join(p.relative_to(PACKAGE.parent).with_suffix("").parts))
        if own in (None, "__face__") or p == PACKAGE / "__init__.py":
            continue
        for mod, names, line in imports(p):
            target = package_of(mod)
            if target is None:
                continue
            if target == "__face__":  # from stlcg_cli import __version__ (or a subpackage)
                if all(n == "__version__" for n in names):
                    continue
                bad.append(f"{p.relative_to(PACKAGE)}:{line}: imports the face {names}")
                continue
            if RANKS[target] > RANKS[own]:
                bad.append(f"{p.relative_to(PACKAGE)}:{line}: {own} ({RANKS[own]}) imports "
                           f"{mod} ({target}, {RANKS[target]})")
    assert not bad, bad


def test_no_private_module_is_imported_from_another_package():
    bad = []
    for p in modules():
        own = ".".join(p.relative_to(PACKAGE.parent).parts[:-1])
        for mod, names, line in imports(p):
            parts = mod.split(".")
            if not mod.startswith("stlcg_cli.") or len(parts) < 3:
                continue
            package = ".".join(parts[:2])
            private = any(part.startswith("_") for part in parts[2:])
            if private and not (own == package or own.startswith(package + ".")):
                bad.append(f"{p.relative_to(PACKAGE)}:{line}: {mod}")
            # a package's private module by name: from ..mip import _build
            if len(parts) == 2 and any(n.startswith("_") and n != "__version__"
                                       for n in names) and not own.startswith(mod):
                bad.append(f"{p.relative_to(PACKAGE)}:{line}: {mod} {names}")
    assert not bad, bad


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
