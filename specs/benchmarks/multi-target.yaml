# yaml-language-server: $schema=../../stlcg_cli/schemas/mission.schema.json
#
# stlpy's RandomMultitarget benchmark (stlpy/benchmarks/random_multitarget.py, settings of
# examples/multitarget.py: 1 obstacle, 5 groups of 2 targets, T = 25, seed 0): a planar
# double integrator starting at (5, 2) must reach at least one target of EACH group and
# always avoid the obstacle:
#   and_i (or_j F[0, T] T_i^j) and G[0, T] not O.
# The boxes below are the ones stlpy's generator draws with NumPy's legacy seed 0
# (np.random.seed(0); uniform(0, 9) for each corner), rounded to 4 decimals.
# Bounds as in stlpy: arena [0, 10]^2 and |v| <= 1 per axis (hard constraints), |u| <= 0.5.
# Differences: exact zero-order hold at dt = 1 s; uncertain start px, py in +-0.05 m.
# Intervals that span the whole horizon are written unbounded (F, G, U): at t = 0 over a trace
# that ends at the horizon they are the same formula, and cheaper to compile and encode.
name: bench-multi-target
description: stlpy random multi-target (one target of each of 5 groups, one obstacle).

dynamics: {model: double-integrator-2d, params: {mass: 1.0}}
time: {horizon: 25.0, dt: 1.0}

regions:
  obstacle: {box: {px: [4.9393, 6.9393], py: [6.4367, 8.4367]}}
  t1a: {box: {px: [5.4249, 6.4249], py: [4.9039, 5.9039]}}
  t1b: {box: {px: [3.8129, 4.8129], py: [5.8130, 6.8130]}}
  t2a: {box: {px: [3.9383, 4.9383], py: [8.0260, 9.0260]}}
  t2b: {box: {px: [8.6730, 9.6730], py: [3.4510, 4.4510]}}
  t3a: {box: {px: [7.1255, 8.1255], py: [4.7601, 5.7601]}}
  t3b: {box: {px: [5.1124, 6.1124], py: [8.3304, 9.3304]}}
  t4a: {box: {px: [0.6393, 1.6393], py: [0.7842, 1.7842]}}
  t4b: {box: {px: [0.1820, 1.1820], py: [7.4936, 8.4936]}}
  t5a: {box: {px: [7.0034, 8.0034], py: [7.8301, 8.8301]}}
  t5b: {box: {px: [8.8076, 9.8076], py: [7.1924, 8.1924]}}
groups:
  target_groups: [[t1a, t1b], [t2a, t2b], [t3a, t3b], [t4a, t4b], [t5a, t5b]]

formulas:
  visit_all_groups: "forall g in target_groups: exists t in g: F inside(t)"
  avoid: "G outside(obstacle)"
spec: "visit_all_groups and avoid"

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
  initial_state: {px: [4.95, 5.05], py: [1.95, 2.05]}

cost:
  state_weights: {vx: 1.0e-4, vy: 1.0e-4}
  input_weights: {ux: 1.0e-4, uy: 1.0e-4}

planner: {method: cg, smoothing: 100}
