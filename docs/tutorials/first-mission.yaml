# yaml-language-server: $schema=../../stlcg_cli/schemas/mission.schema.json
name: first-mission
dynamics: {model: single-integrator}
time: {horizon: 5.0, dt: 0.25}
signals:
  goal_distance: "norm(px - 3, py - 1)"
  post_distance: "norm(px - 1.5, py - 0.5)"
formulas:
  reach: "F[0, 5] (goal_distance <= 0.4)"
  avoid: "G (post_distance >= 0.5)"
spec: "reach and avoid"
design:
  kind: open-loop
  input_bounds: {vx: [-1, 1], vy: [-1, 1]}
exogenous:
  initial_state: {px: [-0.2, 0.2], py: [-0.2, 0.2]}
cost: {effort_weight: 0.01}
