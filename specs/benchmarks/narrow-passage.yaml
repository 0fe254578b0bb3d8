# yaml-language-server: $schema=../../stlcg_cli/schemas/mission.schema.json
#
# stlpy's NarrowPassage benchmark (stlpy/benchmarks/narrow_passage.py, settings of
# examples/narrow_passage.py, T = 25): a planar double integrator starting at (3, 3.6) must
# reach one of two goals while always avoiding four obstacles, two of which leave a narrow
# gap (0.5 m between (2, 5) x (4, 6) and (5.5, 9) x (3.8, 5.7)):
#   F[0, T] (G1 or G2) and G[0, T] (and_i not O_i).
# Bounds as in stlpy: arena [0, 10]^2 and |v| <= 1 per axis (hard constraints), |u| <= 0.5.
# Differences: exact zero-order hold at dt = 1 s; uncertain start px, py in +-0.05 m (the
# passages are at least 0.5 m wide, so a 0.05 m margin fits through them).
# Intervals that span the whole horizon are written unbounded (F, G, U): at t = 0 over a trace
# that ends at the horizon they are the same formula, and cheaper to compile and encode.
name: bench-narrow-passage
description: stlpy narrow passage (one of two goals, four obstacles, a narrow gap).

dynamics: {model: double-integrator-2d, params: {mass: 1.0}}
time: {horizon: 25.0, dt: 1.0}

regions:
  o1: {box: {px: [2, 5], py: [4, 6]}}
  o2: {box: {px: [5.5, 9], py: [3.8, 5.7]}}
  o3: {box: {px: [4.6, 8], py: [0.5, 3.5]}}
  o4: {box: {px: [2.2, 4.4], py: [6.4, 11]}}
  g1: {box: {px: [7, 8], py: [8, 9]}}
  g2: {box: {px: [9.5, 10.5], py: [1.5, 2.5]}}
groups:
  obstacles: [o1, o2, o3, o4]
  goals: [g1, g2]

formulas:
  reach: "F (exists g in goals: inside(g))"
  avoid: "G (forall o in obstacles: outside(o))"
spec: "reach and avoid"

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
  initial_state: {px: [2.95, 3.05], py: [3.55, 3.65]}

cost:
  state_weights: {vx: 1.0e-3, vy: 1.0e-3}
  input_weights: {ux: 1.0e-3, uy: 1.0e-3}

planner: {method: cg, smoothing: 100}
