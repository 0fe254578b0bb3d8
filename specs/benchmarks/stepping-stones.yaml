# yaml-language-server: $schema=../../stlcg_cli/schemas/mission.schema.json
#
# stlpy's SteppingStones benchmark (stlpy/benchmarks/stepping_stones.py, settings of
# examples/stepping_stones.py: 15 stones, T = 15, seed 1): a planar double integrator
# starting at (2, 1.3) may only ever stand on one of 15 stepping stones and must reach the
# last one:
#   G[0, T] (or_i S_i) and F[0, T] S_15.
# The stones are the 1 m boxes stlpy's generator draws with NumPy's legacy seed 1
# (np.random.seed(1); uniform(0, 9) for each corner), rounded to 4 decimals.
# Bounds as in stlpy: arena [0, 10]^2 and |v| <= 1 per axis (hard constraints), |u| <= 0.5.
# Differences: exact zero-order hold at dt = 1 s; uncertain start px, py in +-0.02 m around
# (2, 1.3), which lies 0.32 m inside stone s3. The box is small because the problem is tight:
# the best nominal plan stays only about 0.053 m inside the stones (the nominal MILP's
# optimum with box-face margins), and an open-loop plan shifts with its start, so a start
# box of +-d leaves a worst-case margin of about 0.053 - d.
# Intervals that span the whole horizon are written unbounded (F, G, U): at t = 0 over a trace
# that ends at the horizon they are the same formula, and cheaper to compile and encode.
name: bench-stepping-stones
description: stlpy stepping stones (always on some stone, reach the last one).

dynamics: {model: double-integrator-2d, params: {mass: 1.0}}
time: {horizon: 15.0, dt: 1.0}

regions:
  s1:  {box: {px: [3.7532, 4.7532], py: [6.4829, 7.4829]}}
  s2:  {box: {px: [0.0010, 1.0010], py: [2.7210, 3.7210]}}
  s3:  {box: {px: [1.3208, 2.3208], py: [0.8310, 1.8310]}}
  s4:  {box: {px: [1.6763, 2.6763], py: [3.1100, 4.1100]}}
  s5:  {box: {px: [3.5709, 4.5709], py: [4.8494, 5.8494]}}
  s6:  {box: {px: [3.7728, 4.7728], py: [6.1670, 7.1670]}}
  s7:  {box: {px: [1.8401, 2.8401], py: [7.9031, 8.9031]}}
  s8:  {box: {px: [0.2465, 1.2465], py: [6.0342, 7.0342]}}
  s9:  {box: {px: [3.7557, 4.7557], py: [5.0282, 6.0282]}}
  s10: {box: {px: [1.2635, 2.2635], py: [1.7829, 2.7829]}}
  s11: {box: {px: [7.2067, 8.2067], py: [8.7144, 9.7144]}}
  s12: {box: {px: [2.8208, 3.8208], py: [6.2309, 7.2309]}}
  s13: {box: {px: [7.8875, 8.8875], py: [8.0515, 9.0515]}}
  s14: {box: {px: [0.7654, 1.7654], py: [0.3515, 1.3515]}}
  s15: {box: {px: [1.5285, 2.5285], py: [7.9033, 8.9033]}}
groups:
  stones: [s1, s2, s3, s4, s5, s6, s7, s8, s9, s10, s11, s12, s13, s14, s15]

formulas:
  on_stones: "G (exists s in stones: inside(s))"
  reach: "F inside(s15)"
spec: "on_stones and reach"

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
  initial_state: {px: [1.98, 2.02], py: [1.28, 1.32]}

cost:
  state_weights: {vx: 1.0e-4, vy: 1.0e-4}
  input_weights: {ux: 1.0e-4, uy: 1.0e-4}

planner: {method: cg, smoothing: 100}
