# yaml-language-server: $schema=../stlcg_cli/schemas/mission.schema.json
#
# Mission 2 of Dawson & Fan, "Robust Counterexample-guided Optimization for Planning from
# Differentiable Temporal Logic" (IROS 2022): loiter, then rendezvous. Mission 1 (reach the
# target under the speed limit) plus: at some point spend T_obs = 10 s between 2 m and 3 m
# from the target. Settings are the paper's (see shared/REFERENCE.md).
name: satellite-mission-2
description: >
  Loiter-then-rendezvous (paper mission 2): psi_2 = psi_1 and F(G[0, 10](2 <= r and r <= 3)),
  robust to the chaser's initial position and velocity.

dynamics:
  model: cw-satellite
  params:
    # The reference implementation's value, kept so that the paper's results can be
    # reproduced: with a = 353e3 m, n = sqrt(mu / a^3) = 0.0952 rad/s, a 66 s orbit. This is
    # NOT a real orbit 353 km above the Earth (that has a = 6731 km, n = 1.14e-3 rad/s); see
    # satellite-mission-1-leo.yaml for a physically realistic orbit.
    semi_major_axis: 353000.0   # m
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
  loiter: "F (G[0, 10] (2.0 <= r and r <= 3.0))"   # observe from 2-3 m for T_obs = 10 s

spec: "reach and speed_limit and loiter"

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
