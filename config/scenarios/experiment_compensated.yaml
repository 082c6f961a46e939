# Paper sections 7.2 and 7.4, Fig. 18 (right) (docs/design.md#scenarios).
name: experiment_compensated
description: >-
  As experiment_uncompensated with the compensation on (whole pull region, k = 2) and hits
  lasting 0.8 s: MOBY forward 2 m at 0.05 m/s, reverse, 0.5 m/s perpendicular hits at 10 s and
  22 s into the reverse. Commands every 4 ms.
paper: "the chassis recovers its heading after each hit (Fig. 18 right)"
params: moby
model: kinematic
dt: 0.004
initial:
  x: 0.0
  y: 0.0
  theta_p_deg: 0.0
  theta_c_deg: 5.0
  beta_deg: -90.0
command:
  profile:
    - [0.0, 0.05, 0.0, 0.0]
    - [40.0, 0.05, 0.0, 0.0]
    - [40.0, -0.05, 0.0, 0.0]
    - [80.0, -0.05, 0.0, 0.0]
hits:
  - {start: 50.0, duration: 0.8, vx: 0.0, vy: 0.5}
  - {start: 62.0, duration: 0.8, vx: 0.0, vy: -0.5}
compensation:
  enabled: true
  gain: 2.0
  region:
    - {speed_min: 0.0, offset_min_deg: -90.0, offset_max_deg: 90.0}
