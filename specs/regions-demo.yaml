# yaml-language-server: $schema=../stlcg_cli/schemas/mission.schema.json
#
# Regions and quantifiers: a point robot (single integrator, velocity commands) starting near
# the origin must reach the goal box within 8 s while keeping clear of every obstacle of a
# group: a disc and a square block that sit between it and the goal. The robustness of
# inside() / outside() is the signed Euclidean distance to the region, in metres.
name: regions-demo
description: >
  Reach a box goal avoiding two obstacles (a disc and a box) written once as named regions
  and quantified over with forall.

dynamics:
  model: single-integrator

time:
  horizon: 8.0
  dt: 0.5

regions:
  goal:  {box: {px: [3.5, 4.5], py: [3.5, 4.5]}}
  post:  {ball: {center: {px: 2, py: 1.5}, radius: 0.6}}
  block: {box: {px: [0.8, 1.6], py: [2.2, 3.0]}}
  arena: {polygon: {over: [px, py], vertices: [[-1, -1], [5, -1], [5, 5], [-1, 5]]}}

groups:
  obstacles: [post, block]

formulas:
  reach: "F[0, 8] inside(goal)"
  avoid: "forall o in obstacles: G outside(o)"

spec: "reach and avoid and G inside(arena)"

design:
  kind: open-loop
  input_bounds: {vx: [-1, 1], vy: [-1, 1]}

exogenous:
  initial_state:
    px: [-0.1, 0.1]
    py: [-0.1, 0.1]

cost:
  effort_weight: 1.0e-3

planner:
  method: cg
  initial_examples: 4
  max_rounds: 5
  smoothing: 100
  tolerance: 0.05
