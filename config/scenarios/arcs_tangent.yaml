# Paper section 5, rules 1 and 2: strategy A on the path of Fig. 10 (docs/design.md#scenarios).
name: arcs_tangent
description: >-
  The path of Fig. 10 (60 deg arc R 5 m left, 90 deg arc R 8 m right, 5 m straight) driven in
  pull with strategy A: a G1 chain of arcs and lines starting tangent to the pure pull
  direction, compensated (k = 2, whole pull region) where its curvature jumps, and replanned
  every second with a biarc that merges back into the path 1.5 m ahead. Speed up to 1 m/s at
  0.5 m/s^2, commands every 4 ms.
paper: "G1 tangent arcs with radii above d1 keep the robot in pull; replanning merges back into the path (section 5)"
params: otbot1
model: kinematic
dt: 0.004
initial:
  align: pull_tangent
  theta_p_deg: 0.0
  beta_deg: 90.0
command:
  path:
    start: [0.0, 0.0]
    heading_deg: 0.0
    segments:
      - {arc: {radius: 5.0, angle_deg: 60.0}}
      - {arc: {radius: 8.0, angle_deg: -90.0}}
      - {line: 5.0}
  strategy: tangent_arcs
  v_max: 1.0
  a_max: 0.5
  radius_margin: 1.5
  replan_period: 1.0
  lookahead: 1.5
compensation:
  enabled: true
  gain: 2.0
