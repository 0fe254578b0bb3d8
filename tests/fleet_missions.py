"""Small fleet mission texts shared by the fleet tests (tests/mission, tests/cli)."""

from __future__ import annotations

AGENT = """\
    dynamics: {{model: {model}}}
    design: {{kind: open-loop, input_bounds: {{{inputs}}}, knot_every: 2}}
    exogenous: {{initial_state: {{px: [{x0}, {x1}], py: [-0.05, 0.05]}}}}
    constraints:
      arena: {{expr: px, bounds: [-1, 4]}}
    cost: {{input_weights: {{{first}: 0.01}}}}
"""
INPUTS = {"single-integrator": ("vx: [-2, 2], vy: [-2, 2]", "vx"),
          "double-integrator-2d": ("ux: [-1, 1], uy: [-1, 1]", "ux")}


def agent_block(model: str, x: float) -> str:
    inputs, first = INPUTS[model]
    return AGENT.format(model=model, inputs=inputs, first=first, x0=x - 0.05, x1=x + 0.05)


def fleet_text(models=("single-integrator", "single-integrator"), extra: str = "") -> str:
    agents = "".join(f"  a{i}:\n{agent_block(m, 3.0 * (i - 1))}"
                     for i, m in enumerate(models, 1))
    names = ", ".join(f"a{i}" for i in range(1, len(models) + 1))
    return f"""\
name: tiny-fleet
time: {{horizon: 2.0, dt: 0.5}}
agents:
{agents}regions:
  goal: {{ball: {{center: {{px: 1.5, py: 1}}, radius: 0.5}}}}
groups:
  fleet: [{names}]
formulas:
  reach: "forall a in fleet: F inside(goal)"
  apart: "forall a, b in fleet: G (dist(a, b) >= 0.3)"
spec: "reach and apart"
{extra}"""


def one_agent_text(model: str, x: float) -> str:
    block = agent_block(model, x).replace("\n    ", "\n")[4:]
    return f"name: one\ntime: {{horizon: 2.0, dt: 0.5}}\n{block}spec: \"F (px >= 0)\"\n"
