# Paper section 7.1, Figs. 7, 14 (right) and 16 (docs/design.md#scenarios).
name: reversal_compensated
description: >-
  Chassis anti-parallel to +x (1 deg off, the perturbation that starts the drift), beta = 0,
  pulled along +x: accelerate for T/4 to 1.2 m/s, hold, decelerate over the last T/4, T = 6.6 s,
  commands at 1 kHz. Compensation (eq. 25, k = 2) on from the start.
paper: "chassis stays in pull (Fig. 7); peak wheel torque 5.22 N m; friction demand near the 94.5 N the acceleration alone needs"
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
  enabled: true
  gain: 2.0
