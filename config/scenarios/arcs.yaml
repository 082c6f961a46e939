# Paper section 5, Figs. 10 and 11: strategy B, the axle-ICR arcs (docs/design.md#scenarios).
name: arcs
description: >-
  A 60 deg arc of radius 5 m (left), then a 90 deg arc of radius 8 m (right), then 5 m straight,
  driven in pull with strategy B: every 4 ms command is an arc centred on the wheel-axle line of
  the previous instant, so gamma stays at gamma_goal without compensation. The curvature ramps
  uniformly over 1 m around each junction. Speed up to 1 m/s at 0.5 m/s^2.
paper: "the axle-ICR strategy follows the path; tighter turns grow the position error (Fig. 11)"
params: otbot1
model: kinematic
dt: 0.004
initial:
  align: gamma_goal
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
  strategy: axle_icr
  v_max: 1.0
  a_max: 0.5
  radius_margin: 1.5
  ramp_length: 1.0
compensation:
  enabled: false
