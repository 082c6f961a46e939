# Paper sections 7.2 and 7.3, Fig. 18 (left) (docs/design.md#scenarios).
name: experiment_uncompensated
description: >-
  MOBY: forward 2 m at 0.05 m/s (push, which aligns the chassis), then reverse (pure pull). At
  10 s into the reverse a 0.5 m/s perpendicular "hit" is added to the command for 0.4 s; at
  22 s the same to the other side. Commands every 4 ms. No compensation.
paper: "the first hit starts a chassis flip (Fig. 18 left)"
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
  - {start: 50.0, duration: 0.4, vx: 0.0, vy: 0.5}
  - {start: 62.0, duration: 0.4, vx: 0.0, vy: -0.5}
compensation:
  enabled: false
