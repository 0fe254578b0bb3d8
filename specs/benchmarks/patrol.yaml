# yaml-language-server: $schema=../../stlcg_cli/schemas/mission.schema.json
#
# Not from stlpy: a recurrence (patrol) task, the kind of persistent-surveillance
# specification used throughout the STL planning literature, added because it stresses the
# planner differently from the seven stlpy scenarios: nested temporal operators
# (G of F, whose robustness depends on every window of the trace) and a route that must
# alternate between two stations around a wall, instead of a single sequence of visits.
# A planar double integrator (dt = 1 s, exact zero-order hold, |u| <= 0.5, |v| <= 1 per
# axis, arena [0, 10]^2 as hard constraints) starting near (2, 5) must, at every time of
# the first 12 s, visit station A within the next 14 s and station B within the next 14 s,
# and always keep out of the wall between them (one way around the wall takes about 8 s):
#   G[0, 12] (F[0, 14] A and F[0, 14] B) and G not W.
# Uncertain start: px, py in +-0.05 m (the stations are 1.2 m boxes).
# Intervals that span the whole horizon are written unbounded (F, G, U): at t = 0 over a trace
# that ends at the horizon they are the same formula, and cheaper to compile and encode.
name: bench-patrol
description: recurrence patrol between two stations around a wall (G F), uncertain start.

dynamics: {model: double-integrator-2d, params: {mass: 1.0}}
time: {horizon: 26.0, dt: 1.0}

regions:
  station_a: {box: {px: [1.4, 2.6], py: [4.4, 5.6]}}
  station_b: {box: {px: [7.4, 8.6], py: [4.4, 5.6]}}
  wall:      {box: {px: [4.5, 5.5], py: [4.0, 6.0]}}

formulas:
  patrol: "G[0, 12] (F[0, 14] inside(station_a) and F[0, 14] inside(station_b))"
  avoid: "G outside(wall)"
spec: "patrol and avoid"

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
  initial_state: {px: [1.95, 2.05], py: [4.95, 5.05]}

cost:
  state_weights: {vx: 1.0e-4, vy: 1.0e-4}
  input_weights: {ux: 1.0e-4, uy: 1.0e-4}

planner: {method: cg, smoothing: 100}
