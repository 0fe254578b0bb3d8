# yaml-language-server: $schema=../stlcg_cli/schemas/mission.schema.json
#
# A small reach-avoid problem in the spirit of the paper's aerial-robot example: a 1 kg point
# mass starting near the origin must reach a goal disc at (4, 4) within 10 s, always keep clear
# of an obstacle disc at (2, 2) that sits on the straight line there, and stay inside the
# 12 m x 12 m arena, whatever its exact start and however a bounded wind pushes it.
name: reach-avoid-2d
description: >
  Planar double integrator with a tracking controller: reach a goal, avoid an obstacle and
  stay in bounds, robust to the start position and to wind.

dynamics:
  model: double-integrator-2d
  params:
    mass: 1.0   # kg

time:
  horizon: 10.0   # s: 50 steps of 0.2 s
  dt: 0.2

signals:
  goal_distance: "norm(px - 4, py - 4)"       # m to the goal's centre
  obstacle_distance: "norm(px - 2, py - 2)"   # m to the obstacle's centre

formulas:
  reach: "F[0, 10] (goal_distance <= 0.5)"
  avoid: "G (obstacle_distance >= 0.6)"
  stay_in_bounds: "G (abs(px) <= 6 and abs(py) <= 6)"

spec: "reach and avoid and stay_in_bounds"

design:
  kind: tracking
  bounds: [-10, 10]
  knot_every: 5            # a reference knot every second ...
  interpolation: linear    # ... joined by straight lines: 11 knots
  init:
    K:                     # a PD gain: 1 N/m, 2 N s/m on each axis
      - [1, 0, 2, 0]
      - [0, 1, 0, 2]

exogenous:
  initial_state:
    px: [-0.1, 0.1]
    py: [-0.1, 0.1]
  disturbance:             # wind: a force in N at every step, each axis in [-0.05, 0.05]
    wx: 0.05
    wy: 0.05

cost:
  effort_weight: 1.0e-3

planner:
  method: cg
  initial_examples: 8
  max_rounds: 10
  smoothing: 1000
  tolerance: 0.1
