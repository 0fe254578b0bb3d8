# yaml-language-server: $schema=../stlcg_cli/schemas/mission.schema.json
#
# Mission 1 of Dawson & Fan (IROS 2022), the low-speed rendezvous, about a real low Earth
# orbit: the target circles 353 km above the Earth, so a = 6731 km and n = 1.14e-3 rad/s
# (a 92-minute orbit). Everything else is as in satellite-mission-1.yaml. Over the 200 s
# horizon the target moves only n * 200 s = 0.23 rad along its orbit, so the coupling between
# axes is much weaker than in the paper's setting.
name: satellite-mission-1-leo
description: >
  Low-speed satellite rendezvous (paper mission 1) about a real orbit 353 km above the Earth.

dynamics:
  model: cw-satellite
  params:
    # Earth radius 6378 km + 353 km altitude. (The paper's "353 km" reference value,
    # a = 353e3 m, is in satellite-mission-1.yaml.)
    semi_major_axis: 6731000.0  # m
    mass: 500.0                 # kg

time:
  horizon: 200.0   # s: 100 steps of 2 s
  dt: 2.0

signals:
  r: "norm(px, py, pz)"   # distance to the target (m)
  v: "norm(vx, vy, vz)"   # speed (m/s)

formulas:
  reach: "F (r <= 0.1)"                        # eventually dock
  speed_limit: "(r >= 2.0) U (G (v <= 0.1))"   # stay 2 m away until slow for good

spec: "reach and speed_limit"

design:
  # u_k = u_ref(k) - K (x_k - x_ref(k)): a plan and its tracking gain, optimised together.
  kind: tracking
  bounds: [-100, 100]   # every entry of K, u_ref and x_ref; no separate thrust limit
  init:
    K:                  # [50 I | 50 I]; the plan starts at zero
      - [50, 0, 0, 50, 0, 0]
      - [0, 50, 0, 0, 50, 0]
      - [0, 0, 50, 0, 0, 50]

exogenous:
  initial_state:        # nominal = the box centre
    px: [10, 13]
    py: [10, 13]
    pz: [-3, 3]
    vx: [-1, 1]
    vy: [-1, 1]
    vz: [-1, 1]

cost:
  effort_weight: 5.0e-5   # lambda, per N s of total impulse

planner:
  method: cg
  initial_examples: 8     # N0
  max_rounds: 10          # M
  smoothing: 1000         # k of the soft max / min while optimising
  tolerance: 0.1          # stop when chi* moves less than this
  inner_iterations: 500
  adversary_iterations: 100  # steps of each of the adversary's 16 local searches
  objective: mean
