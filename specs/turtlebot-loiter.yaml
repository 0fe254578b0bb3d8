# yaml-language-server: $schema=../stlcg_cli/schemas/mission.schema.json
#
# The Turtlebot 3 demonstration of Dawson & Fan (IROS 2022): from a start pose known only to a
# few centimetres and 0.01 rad, drive an open-loop plan that eventually parks within 0.2 m of
# the origin for good, and at some point first circles at 0.5-1.0 m from it for 10 s.
name: turtlebot-loiter
description: >
  Unicycle (Turtlebot 3), open-loop speed and turn-rate plan: F(G(r <= 0.2)) and
  F(G[0, 10](0.5 <= r and r <= 1.0)) with r the distance to the origin.

dynamics:
  model: dubins

time:
  horizon: 30.0   # s: 300 steps of 0.1 s
  dt: 0.1

signals:
  r: "norm(x, y)"   # distance to the origin (m)

formulas:
  park: "F (G (r <= 0.2))"
  loiter: "F (G[0, 10] (0.5 <= r and r <= 1.0))"

spec: "park and loiter"

design:
  kind: open-loop
  input_bounds:
    v: [0.1, 0.5]     # m/s
    omega: [-1, 1]    # rad/s
  # init: the plan starts at each input's box centre (v = 0.3, omega = 0)

exogenous:
  initial_state:
    x: [-1.25, -1.15]
    y: [-1.55, -1.45]
    heading: [1.5607963, 1.5807963]   # pi/2 +- 0.01 rad: facing +y

cost:
  effort_weight: 0.0   # J = -rho

planner:
  method: cg
  initial_examples: 8
  max_rounds: 10
  smoothing: 1000
  tolerance: 0.1
