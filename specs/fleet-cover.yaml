# yaml-language-server: $schema=../stlcg_cli/schemas/mission.schema.json
#
# Three robots must cover three targets between them, never closer than 0.5 m to each other:
# every target is visited by some robot (which robot is the planner's choice), and no robot
# leaves the arena or enters the pillar in its middle. Single integrators (|v| <= 1 m/s per
# axis), sampled every 0.5 s; each start is uncertain by +-0.05 m per axis.
name: fleet-cover
description: Three robots cover three targets between them, 0.5 m apart, around a pillar.

time: {horizon: 12.0, dt: 0.5}

agents:
  r1: &robot
    dynamics: {model: single-integrator}
    design:
      kind: open-loop
      input_bounds: {vx: [-1, 1], vy: [-1, 1]}
      knot_every: 2
      interpolation: linear
    exogenous: {initial_state: {px: [0.95, 1.05], py: [0.95, 1.05]}}
    constraints:
      arena_x: {expr: px, bounds: [0, 8]}
      arena_y: {expr: py, bounds: [0, 8]}
    cost: {input_weights: {vx: 0.001, vy: 0.001}}
  r2: {<<: *robot, exogenous: {initial_state: {px: [3.95, 4.05], py: [0.95, 1.05]}}}
  r3: {<<: *robot, exogenous: {initial_state: {px: [6.95, 7.05], py: [0.95, 1.05]}}}

regions:
  pillar: {box: {px: [3, 5], py: [3, 5]}}
  t1: {ball: {center: {px: 1, py: 7}, radius: 0.4}}
  t2: {ball: {center: {px: 4, py: 7}, radius: 0.4}}
  t3: {ball: {center: {px: 7, py: 6}, radius: 0.4}}
groups:
  robots: [r1, r2, r3]
  targets: [t1, t2, t3]

formulas:
  cover: "forall t in targets: exists a in robots: F inside(t, a)"
  avoid: "forall a in robots: G outside(pillar)"
  apart: "forall a, b in robots: G (dist(a, b) >= 0.5)"
spec: "cover and avoid and apart"

planner: {smoothing: 30}
