# Paper section 7.1, Figs. 6, 14 (left) and 15 (docs/design.md#scenarios).
name: reversal_uncompensated
description: >-
  Chassis anti-parallel to +x (1 deg off, the perturbation that starts the drift), beta = 0,
  pulled along +x: accelerate for T/4 to 1.2 m/s, hold, decelerate over the last T/4, T = 6.6 s,
  commands at 1 kHz. No compensation.
paper: "chassis switches pull to push (Fig. 6); peak wheel torque 12.38 N m; peak friction demand 225.1 N"
params: otbot1
model: inverse
dt: 0.001
initial:
  x: 0.0
  y: 0.0
  theta_p_deg: 0.0
  theta_c_deg: 179.0
  beta_deg: 0.0
command:
  trapezoid: {direction_deg: 0.0, speed: 1.2, duration: 6.6, ramp_fraction: 0.25}
compensation:
  enabled: false
