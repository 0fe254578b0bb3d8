# yaml-language-server: $schema=../../stlcg_cli/schemas/mission.schema.json
#
# stlpy's NonlinearReachAvoid benchmark (stlpy/benchmarks/nonlinear_reach_avoid.py, settings
# of examples/nonlinear_reach_avoid.py: unicycle, dt = 0.1 s, T = 15 steps): starting at
# (1, 2) heading 0, reach the goal disc centred at (7.5, 8.5), radius 0.75, and always avoid
# the obstacle disc centred at (3.5, 5), radius 1.5:
#   G[0, T] not O and F[0, T] G.
# Inputs as in stlpy: v in [0, 10] m/s, omega in [-5, 5] rad/s (an open-loop design's box);
# the workspace |x|, |y| <= 10 is a hard constraint.
# Differences: stlplan's unicycle integrates with RK4 (4 substeps per 0.1 s step; stlpy uses
# one Euler step); the start is uncertain: x, y in +-0.05 m and heading in +-0.02 rad. An
# open-loop heading error of 0.02 rad grows to about 0.2 m of position error over the 9 m
# trip, well inside the goal's 0.75 m radius.
# Intervals that span the whole horizon are written unbounded (F, G, U): at t = 0 over a trace
# that ends at the horizon they are the same formula, and cheaper to compile and encode.
name: bench-unicycle-reach-avoid
description: stlpy nonlinear reach-avoid (unicycle, disc goal and obstacle), uncertain start.

dynamics: {model: dubins}
time: {horizon: 1.5, dt: 0.1}

regions:
  goal:     {ball: {center: {x: 7.5, y: 8.5}, radius: 0.75}}
  obstacle: {ball: {center: {x: 3.5, y: 5.0}, radius: 1.5}}

formulas:
  reach: "F inside(goal)"
  avoid: "G outside(obstacle)"
spec: "reach and avoid"

constraints:
  workspace_x: {expr: x, bounds: [-10, 10]}
  workspace_y: {expr: y, bounds: [-10, 10]}

design:
  kind: open-loop
  input_bounds: {v: [0, 10], omega: [-5, 5]}

exogenous:
  initial_state: {x: [0.95, 1.05], y: [1.95, 2.05], heading: [-0.02, 0.02]}

cost:
  input_weights: {v: 1.0e-4, omega: 1.0e-4}

planner: {method: cg, smoothing: 100}
