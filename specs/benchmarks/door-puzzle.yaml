# yaml-language-server: $schema=../../stlcg_cli/schemas/mission.schema.json
#
# stlpy's DoorPuzzle benchmark (stlpy/benchmarks/door_puzzle.py, settings of
# examples/door_puzzle.py: T = 25, N = 2 key-door pairs): a planar double integrator starting
# at (6, 1) must pick up key i (visit its box) before passing door i, reach the goal behind
# both doors, and always avoid five obstacles:
#   and_i (not D_i U[0, T] K_i) and F[0, T] G and G[0, T] (and_j not O_j).
# Bounds as in stlpy: arena [0, 15] x [0, 10] and |v| <= 2 per axis (hard constraints),
# |u| <= 0.5. Differences: exact zero-order hold at dt = 1 s; until is non-strict (the key
# may be reached at the same step the door would be); uncertain start px, py in +-0.05 m
# (the corridor through the doors is 2 m high and every key 1 m wide).
# Intervals that span the whole horizon are written unbounded (F, G, U): at t = 0 over a trace
# that ends at the horizon they are the same formula, and cheaper to compile and encode.
name: bench-door-puzzle
description: stlpy door puzzle (keys before doors, then the goal; five obstacles).

dynamics: {model: double-integrator-2d, params: {mass: 1.0}}
time: {horizon: 25.0, dt: 1.0}

regions:
  goal:  {box: {px: [14.1, 14.9], py: [4.1, 5.9]}}
  obs1:  {box: {px: [8, 15.01], py: [-0.01, 4]}}
  obs2:  {box: {px: [8, 15.01], py: [6, 10.01]}}
  obs3:  {box: {px: [3.5, 5], py: [-0.01, 2.5]}}
  obs4:  {box: {px: [-0.01, 2.5], py: [4, 6]}}
  obs5:  {box: {px: [3.5, 5], py: [7.5, 10.01]}}
  door1: {box: {px: [12.8, 14], py: [3.99, 6.01]}}
  door2: {box: {px: [11.5, 12.7], py: [3.99, 6.01]}}
  key1:  {box: {px: [1, 2], py: [1, 2]}}
  key2:  {box: {px: [1, 2], py: [8, 9]}}
groups:
  obstacles: [obs1, obs2, obs3, obs4, obs5]
  doors: [door1, door2]
  keys: [key1, key2]

formulas:
  keys_first: "forall (d, k) in zip(doors, keys): outside(d) U inside(k)"
  reach: "F inside(goal)"
  avoid: "G (forall o in obstacles: outside(o))"
spec: "keys_first and reach and avoid"

constraints:
  arena_x: {expr: px, bounds: [0, 15]}
  arena_y: {expr: py, bounds: [0, 10]}
  speed_x: {expr: vx, bounds: [-2, 2]}
  speed_y: {expr: vy, bounds: [-2, 2]}

initial_state: {vx: 0, vy: 0}
design:
  kind: open-loop
  input_bounds: {ux: [-0.5, 0.5], uy: [-0.5, 0.5]}

exogenous:
  initial_state: {px: [5.95, 6.05], py: [0.95, 1.05]}

cost:
  state_weights: {vx: 1.0e-4, vy: 1.0e-4}
  input_weights: {ux: 1.0e-4, uy: 1.0e-4}

# The door puzzle is the hardest combinatorial problem of the suite. With the tightened MILP
# encoding HiGHS proves the nominal optimum in 10-14 s on most seeds and stops at the default
# 15 s limit with a satisfying incumbent on the others (it needed about 75 s, and this file
# gave it 120 s, with the older encoding); cg robustifies either.
planner: {method: cg, smoothing: 100}
