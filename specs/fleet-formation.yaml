# yaml-language-server: $schema=../stlcg_cli/schemas/mission.schema.json
#
# A leader and two wingmen cross a 10 m arena in a V, through a 3.4 m gap between two rocks:
# the leader must reach the far side, and each wingman must hold its slot (1 m behind, 1 m to
# one side of the leader, within 0.3 m) for the whole crossing. Single integrators
# (|v| <= 1 m/s per axis), sampled every 0.5 s; each start is uncertain by +-0.05 m per axis.
name: fleet-formation
description: Three robots hold a V formation while they cross an arena between two rocks.

time: {horizon: 12.0, dt: 0.5}

agents:
  leader: &robot
    dynamics: {model: single-integrator}
    design:
      kind: open-loop
      input_bounds: {vx: [-1, 1], vy: [-1, 1]}
      knot_every: 2
      interpolation: linear
    exogenous: {initial_state: {px: [1.95, 2.05], py: [4.95, 5.05]}}
    cost: {input_weights: {vx: 0.001, vy: 0.001}}
  left: {<<: *robot, exogenous: {initial_state: {px: [0.95, 1.05], py: [5.95, 6.05]}}}
  right: {<<: *robot, exogenous: {initial_state: {px: [0.95, 1.05], py: [3.95, 4.05]}}}

regions:
  rock_low: {box: {px: [4.5, 5.5], py: [0, 3.3]}}
  rock_high: {box: {px: [4.5, 5.5], py: [6.7, 10]}}
  goal: {box: {px: [9, 10], py: [4, 6]}}
groups:
  fleet: [leader, left, right]
  rocks: [rock_low, rock_high]

formulas:
  arrive: "F[8, 12] G inside(goal, leader)"
  formation: >-
    G (norm(left.px - leader.px + 1, left.py - leader.py - 1) <= 0.3
       and norm(right.px - leader.px + 1, right.py - leader.py + 1) <= 0.3)
  avoid: "forall a in fleet: forall r in rocks: G outside(r)"
spec: "arrive and formation and avoid"

planner: {smoothing: 30}
