"""Figures render to real, non-empty PNG images; the region finder reads specs correctly."""

from __future__ import annotations

import json

import matplotlib.image as mpimg
import pytest
from typer.testing import CliRunner

from stlcg_cli.cli.app import app
from stlcg_cli.mission.loader import parse_mission
from stlcg_cli.plots.regions import Sphere, spheres
from tests.helpers import SMALL


def _is_image(path) -> None:
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    pixels = mpimg.imread(path)
    assert pixels.shape[0] > 100 and pixels.shape[1] > 100
    assert pixels.std() > 0.01  # not a blank canvas


def test_regions_from_signals_and_inline_norms():
    mission = parse_mission(SMALL, "small.yaml")
    assert spheres(mission.spec, dict(mission.signals), {"px", "py"}) == [
        Sphere(("px", "py"), (1.0, 0.0), 0.3)
    ]
    from stlcg_cli.stl.parser import parse_formula

    phi = parse_formula("G (norm(px + 2, py) >= 0.5) and F (1.5 >= norm(px, py))")
    assert spheres(phi, {}, {"px", "py"}) == [
        Sphere(("px", "py"), (-2.0, 0.0), 0.5), Sphere(("px", "py"), (0.0, 0.0), 1.5)
    ]
    assert spheres(parse_formula("norm(px * 2, py) <= 1"), {}, {"px", "py"}) == []


@pytest.fixture(scope="module")
def plan_file(tmp_path_factory):
    folder = tmp_path_factory.mktemp("plot")
    mission = folder / "small.yaml"
    mission.write_text(SMALL)
    out = folder / "plan.json"
    assert CliRunner().invoke(app, ["plan", str(mission), "-o", str(out), "-q"]).exit_code == 0
    return out


def test_plan_figure(plan_file, tmp_path):
    out = tmp_path / "plan.png"
    result = CliRunner().invoke(app, ["plot", str(plan_file), "-o", str(out)])
    assert result.exit_code == 0, result.output
    _is_image(out)


def test_bench_figure(tmp_path):
    rows = [{"mission": m, "method": k, "seed": s, "success": v > 0, "judge_rho": v,
             "wall_s": 1.0 + s, "compile_s": 0.5}
            for m in ("a", "b") for k, v in (("cg", 0.05), ("nominal", -1.0)) for s in range(3)]
    (tmp_path / "results.jsonl").write_text("\n".join(json.dumps(r) for r in rows) + "\n")
    out = tmp_path / "bench.png"
    result = CliRunner().invoke(app, ["plot", str(tmp_path), "-o", str(out)])
    assert result.exit_code == 0, result.output
    _is_image(out)


def test_plot_bad_input_exits_2(tmp_path):
    result = CliRunner().invoke(app, ["plot", str(tmp_path / "nope.json"), "-o", "x.png"])
    assert result.exit_code == 2
    empty = tmp_path / "empty"
    empty.mkdir()
    result = CliRunner().invoke(app, ["plot", str(empty), "-o", str(tmp_path / "x.png")])
    assert result.exit_code == 2 and "no benchmark rows" in result.stderr
