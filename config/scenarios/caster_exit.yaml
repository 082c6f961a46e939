# Paper section 8.1, Fig. 17: the caster leaves its unstable equilibrium (docs/design.md#scenarios).
name: caster_exit
description: >-
  Compensated pure pull along +x with the reversal's command (up to 1.2 m/s in T/4, hold,
  stop; T = 6.6 s, 1 kHz), the chassis exactly anti-parallel to +x and the caster at its
  unstable equilibrium for pulling, beta = -90 deg, 1e-12 deg off. The caster holds through the
  acceleration and leaves during the hold; its swing shows in the wheel torques.
paper: "the caster leaves its equilibrium during the hold; torque peak from the caster (Fig. 17, 12.38 N m on the right wheel)"
params: otbot1
model: inverse
dt: 0.001
initial:
  x: 0.0
  y: 0.0
  theta_p_deg: 0.0
  theta_c_deg: 180.0
  beta_deg: -89.999999999999
command:
  trapezoid: {direction_deg: 0.0, speed: 1.2, duration: 6.6, ramp_fraction: 0.25}
compensation:
  enabled: true
  gain: 2.0
