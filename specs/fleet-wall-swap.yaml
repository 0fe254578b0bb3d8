# yaml-language-server: $schema=../stlcg_cli/schemas/mission.schema.json
#
# Four robots swap rooms through a gap in a wall, the two-room scenario of Sun, Chen, Mitra and
# Fan (RA-L 2022, sundw2014/STLPlanning, run_wall-2.py): a 10 x 4 m arena split at y = 2 by a
# wall with a 1 m gap at 4 <= x <= 5; robots start at (2, 0.5), (8, 0.5), (2, 3.5), (8, 3.5)
# and each must end in the other room, at the goal of the same x. Differences: the robots are
# single integrators (|v| <= 1 m/s per axis) sampled every 0.5 s, so the wall is 1 m thick
# (a step of at most 0.5 m cannot jump it); each robot must also pass the gap's centre disc
# (what guides a gradient planner around the wall) and keep 0.25 m from every other robot;
# each start is uncertain by +-0.05 m per axis.
name: fleet-wall-swap
description: Four robots swap rooms through a 1 m gap in a wall, 0.25 m apart (Sun et al.'s wall scenario).

time: {horizon: 16.0, dt: 0.5}

agents:
  r1: &robot
    dynamics: {model: single-integrator}
    design:
      kind: open-loop
      input_bounds: {vx: [-1, 1], vy: [-1, 1]}
      knot_every: 2
      interpolation: linear
    exogenous: {initial_state: {px: [1.95, 2.05], py: [0.45, 0.55]}}
    cost: {input_weights: {vx: 0.001, vy: 0.001}}
  r2: {<<: *robot, exogenous: {initial_state: {px: [7.95, 8.05], py: [0.45, 0.55]}}}
  r3: {<<: *robot, exogenous: {initial_state: {px: [1.95, 2.05], py: [3.45, 3.55]}}}
  r4: {<<: *robot, exogenous: {initial_state: {px: [7.95, 8.05], py: [3.45, 3.55]}}}

regions:
  # the wall's two halves, for the figure (stlplan plot draws every region); the spec states the
  # free space directly: below the wall, above it, or within the gap's column
  wall_left: {box: {px: [0, 4], py: [1.5, 2.5]}}
  wall_right: {box: {px: [5, 10], py: [1.5, 2.5]}}
  gap: {ball: {center: {px: 4.5, py: 2}, radius: 0.5}}
  g1: {ball: {center: {px: 2, py: 3.5}, radius: 0.5}}
  g2: {ball: {center: {px: 8, py: 3.5}, radius: 0.5}}
  g3: {ball: {center: {px: 2, py: 0.5}, radius: 0.5}}
  g4: {ball: {center: {px: 8, py: 0.5}, radius: 0.5}}
groups:
  robots: [r1, r2, r3, r4]
  goals: [g1, g2, g3, g4]     # robot i's goal

formulas:
  avoid: "forall a in robots: G (a.py <= 1.5 or a.py >= 2.5 or (a.px >= 4 and a.px <= 5))"
  cross: "forall a in robots: F inside(gap)"
  reach: "forall (a, g) in zip(robots, goals): F G inside(g)"
  apart: "forall a, b in robots: G (dist(a, b) >= 0.25)"
spec: "avoid and cross and reach and apart"

planner: {smoothing: 30}
