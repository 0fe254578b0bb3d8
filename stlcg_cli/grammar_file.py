"""Where the STL grammar lives: package data in an installed wheel, ``grammars/`` in a source
checkout (the parser reads it; the kept lowerings' key digests it)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def grammar_text() -> str:
    """The grammar's text."""
    packaged = resources.files("stlcg_cli").joinpath("grammars/stl.lark")
    if packaged.is_file():
        return packaged.read_text(encoding="utf-8")
    source_tree = Path(__file__).resolve().parents[1] / "grammars" / "stl.lark"
    return source_tree.read_text(encoding="utf-8")
