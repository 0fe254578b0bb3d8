"""MkDocs hook: the site's figures, drawn by ``stlplan plan`` and ``stlplan plot`` at build time.

Nothing here is committed: every figure is made from a mission or a results folder of this
checkout while the site builds, so a figure cannot show an older planner than the text
beside it. The plans are small (the first tutorial's mission plans in a few seconds) and
each figure is cached under ``.cache/docs-figures/`` by the hash of its inputs and of the
package's source, so ``mkdocs serve`` redraws only what changed.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mkdocs.exceptions import PluginError
from mkdocs.structure.files import File, Files

ROOT = Path(__file__).resolve().parents[2]
CACHE = ROOT / ".cache" / "docs-figures"


@dataclass(frozen=True)
class Figure:
    """A PNG at ``uri`` in the site: ``stlplan plot`` of a plan of ``mission``, or of the
    bench folder ``results``."""

    uri: str
    mission: str | None = None
    results: str | None = None


FIGURES = (
    # the first tutorial's mission: trajectories at the nominal and the worst-case chi, the
    # regions, the robustness of each formula over time
    Figure("images/first-mission.png", mission="docs/tutorials/first-mission.yaml"),
    # the paper's comparison, from the committed bench folder (no planning)
    Figure("images/paper-comparison-50-seeds.png",
           results="benchmarks/results/paper-comparison-50-seeds"),
)


def _stlplan(*args: str, cwd: Path) -> None:
    env = dict(os.environ, STLPLAN_DEBUG="1")
    proc = subprocess.run([sys.executable, "-m", "stlcg_cli.cli.app", *args], cwd=cwd,
                          env=env, capture_output=True, text=True)
    if proc.returncode != 0:
        raise PluginError(f"stlplan {' '.join(args)} exited {proc.returncode}:\n"
                          f"{proc.stdout}{proc.stderr}")


def _key(figure: Figure) -> str:
    digest = hashlib.sha256(repr(figure).encode())
    inputs = [ROOT / p for p in (figure.mission, figure.results) if p]
    for source in sorted((ROOT / "stlcg_cli").rglob("*.py")) + inputs:
        for path in sorted(source.rglob("*")) if source.is_dir() else [source]:
            if path.is_file():
                digest.update(path.relative_to(ROOT).as_posix().encode())
                digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def draw(figure: Figure) -> bytes:
    """The PNG of one figure (from the cache when its inputs are unchanged)."""
    cached = CACHE / f"{_key(figure)}.png"
    if cached.is_file():
        return cached.read_bytes()
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        png = work / "figure.png"
        if figure.mission:
            _stlplan("plan", str(ROOT / figure.mission), "-o", "plan.json", "--quiet", cwd=work)
            _stlplan("plot", "plan.json", "-o", str(png), cwd=work)
        else:
            _stlplan("plot", str(ROOT / str(figure.results)), "-o", str(png), cwd=work)
        data = png.read_bytes()
    CACHE.mkdir(parents=True, exist_ok=True)
    cached.write_bytes(data)
    return data


def on_files(files: Files, config: Any, **_: Any) -> Files:
    """MkDocs event: add every figure to the site's files."""
    for figure in FIGURES:
        files.append(File.generated(config, figure.uri, content=draw(figure)))
    return files
