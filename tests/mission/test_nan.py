"""A NaN robustness of a mission names the signal definition and step where it arose."""

from __future__ import annotations

from pathlib import Path

import pytest

from stlcg_cli.errors import NumericalError
from stlcg_cli.mission.loader import parse_mission
from stlcg_cli.mission.nan import check_robustness
from stlcg_cli.mission.simulate import initial_theta, simulate
from stlcg_cli.mission.spaces import exogenous_space

TEXT = (Path(__file__).resolve().parents[2] / "specs/reach-avoid-2d.yaml").read_text()


def test_a_nan_in_a_signal_definition_is_a_numerical_error_naming_it():
    text = TEXT.replace('"norm(px - 4, py - 4)"', '"sqrt(px - 0.5)"')
    mission = parse_mission(text, "nan.yaml")
    theta = initial_theta(mission)
    chi = exogenous_space(mission).nominal
    rho = float(simulate(mission, theta, chi[None])["robustness"][0])
    with pytest.raises(NumericalError) as info:
        check_robustness(mission, theta, chi, rho, "the nominal robustness")
    message = str(info.value)
    assert message.startswith("nan.yaml: the nominal robustness is NaN")
    assert "sqrt(px - 0.5)" in message and "goal_distance" in message and "step 0" in message


def test_a_finite_robustness_passes():
    mission = parse_mission(TEXT, "ok.yaml")
    check_robustness(mission, initial_theta(mission), exogenous_space(mission).nominal, -1.0)
