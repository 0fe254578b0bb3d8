# yaml-language-server: $schema=../../stlcg_cli/schemas/mission.schema.json
#
# stlpy's EitherOr benchmark (stlpy/benchmarks/either_or.py, settings of
# examples/either_or.py): a planar double integrator starting at (2, 2) must visit ONE of two
# targets and stay there for tau = 5 steps, reach the goal, and always avoid the obstacle,
# within T = 20 steps:
#   F[0, T - tau] (G[0, tau] T1 or G[0, tau] T2) and F[0, T] G and G[0, T] not O.
# The arena [0, 10]^2, the speed limit |v| <= 1 per axis and the input box |u| <= 0.5 are
# stlpy's state and control bounds: here the speed and arena limits are hard constraints,
# kept apart from the spec, and the inputs an open-loop design's box.
# Differences: exact zero-order hold at dt = 1 s (stlpy: p += v, v += u); uncertain start
# px, py in +-0.05 m around (2, 2) (the targets are 1 m wide, so a margin above 0.05 m is
# possible on every clause). The nearer target T1 at (1-2, 6-7) is off the way to the goal:
# a local method that starts towards it, or between both, must choose a disjunct.
# Intervals that span the whole horizon are written unbounded (F, G, U): at t = 0 over a trace
# that ends at the horizon they are the same formula, and cheaper to compile and encode.
name: bench-either-or
description: stlpy either-or (visit one of two targets and dwell, then the goal; avoid).

dynamics: {model: double-integrator-2d, params: {mass: 1.0}}
time: {horizon: 20.0, dt: 1.0}

regions:
  goal:       {box: {px: [7, 8], py: [8, 9]}}
  target_one: {box: {px: [1, 2], py: [6, 7]}}
  target_two: {box: {px: [7, 8], py: [4.5, 5.5]}}
  obstacle:   {box: {px: [3, 5], py: [4, 6]}}
groups:
  targets: [target_one, target_two]

formulas:
  visit: "F[0, 15] (exists t in targets: G[0, 5] inside(t))"
  reach: "F inside(goal)"
  avoid: "G outside(obstacle)"
spec: "visit and reach and avoid"

constraints:
  arena_x: {expr: px, bounds: [0, 10]}
  arena_y: {expr: py, bounds: [0, 10]}
  speed_x: {expr: vx, bounds: [-1, 1]}
  speed_y: {expr: vy, bounds: [-1, 1]}

initial_state: {vx: 0, vy: 0}
design:
  kind: open-loop
  input_bounds: {ux: [-0.5, 0.5], uy: [-0.5, 0.5]}

exogenous:
  initial_state: {px: [1.95, 2.05], py: [1.95, 2.05]}

cost:
  state_weights: {vx: 1.0e-3, vy: 1.0e-3}
  input_weights: {ux: 1.0e-3, uy: 1.0e-3}

planner: {method: cg, smoothing: 100}
