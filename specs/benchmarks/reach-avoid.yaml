# yaml-language-server: $schema=../../stlcg_cli/schemas/mission.schema.json
#
# stlpy's ReachAvoid benchmark (vincekurtz/stlpy, stlpy/benchmarks/reach_avoid.py, with the
# settings of examples/reach_avoid.py), transcribed: a planar double integrator starting at
# (1, 2) must reach the goal box [7, 8] x [8, 9] within T = 10 steps while always avoiding
# the obstacle box [3, 5] x [4, 6].
# Differences from stlpy: dt = 1 s with the exact zero-order-hold discretisation
# (p += v + u/2, v += u; stlpy uses p += v, v += u), inputs boxed to [-1, 1] (stlpy's example
# leaves them free), and the start is uncertain: px, py in +-0.1 m around (1, 2). An open-loop
# plan moves every start by the same offset, so a plan whose nominal margin exceeds 0.1 m
# (the goal box is 1 m wide, margin up to 0.5 m) is robust: the box admits a robust plan.
# Intervals that span the whole horizon are written unbounded (F, G, U): at t = 0 over a trace
# that ends at the horizon they are the same formula, and cheaper to compile and encode.
name: bench-reach-avoid
description: stlpy reach-avoid (double integrator, box goal and obstacle), uncertain start.

dynamics: {model: double-integrator-2d, params: {mass: 1.0}}
time: {horizon: 10.0, dt: 1.0}

regions:
  goal:     {box: {px: [7, 8], py: [8, 9]}}
  obstacle: {box: {px: [3, 5], py: [4, 6]}}

formulas:
  reach: "F inside(goal)"
  avoid: "G outside(obstacle)"
spec: "reach and avoid"

initial_state: {vx: 0, vy: 0}
design:
  kind: open-loop
  input_bounds: {ux: [-1, 1], uy: [-1, 1]}

exogenous:
  initial_state: {px: [0.9, 1.1], py: [1.9, 2.1]}

cost:
  state_weights: {vx: 1.0e-3, vy: 1.0e-3}   # stlpy's Q penalises velocity, R the input
  input_weights: {ux: 1.0e-3, uy: 1.0e-3}

planner: {method: cg, smoothing: 100}
