# The planner's speed profile bounded by the dynamics (issue 17; docs/model.md#the-planners-speed-profile):
# strategy B on tight arcs with a payload high up, faster than the arcs allow.
name: arcs_loaded
description: >-
  otbot1 carrying 60 kg at (0.15, 0.05) m on the platform, its centre of mass 0.7 m high,
  driven in pull with strategy B: 1 m straight, a left arc of radius 1.2 m for 1.5 m, a right
  arc of radius 1.5 m for 1.5 m, 1 m straight, curvature ramps of 0.3 m, up to 1.5 m/s at
  1 m/s^2. With the trapezoid the arcs at speed ask more traction than the dynamic bounds allow
  (drive_node's limiter acts in most periods); with `dynamic_profile: true` the plan slows for
  the arcs and keeps them.
paper: "beyond the paper (section 9's next step): the plan is feasible before it starts"
params: otbot1
model: kinematic
dt: 0.004
initial:
  align: gamma_goal
  theta_p_deg: 0.0
  beta_deg: 0.0
payload: {mass: 60.0, x: 0.15, y: 0.05, height: 0.7}
command:
  path:
    start: [0.0, 0.0]
    heading_deg: 0.0
    segments:
      - {line: 1.0}
      - {arc: {radius: 1.2, angle_deg: 71.6197}}
      - {arc: {radius: 1.5, angle_deg: -57.2958}}
      - {line: 1.0}
  strategy: axle_icr
  v_max: 1.5
  a_max: 1.0
  radius_margin: 1.5
  ramp_length: 0.3
  dynamic_profile: false
compensation:
  enabled: true
  gain: 2.0
