# Paper section 4.2, Fig. 9: a blow to the caster fork during compensated pull
# (docs/design.md#scenarios).
name: impact
description: >-
  Compensated pure pull along +x with the reversal's command (up to 1.2 m/s, hold, stop;
  T = 6.6 s, 1 kHz), forward dynamics with the motors' velocity loops. At t = 3 s, in the hold,
  4000 N push on the caster fork for 25 ms, perpendicular to the chassis (towards its left).
  The chassis is deflected; the compensation brings it back to its orientation, and the path
  keeps an offset.
paper: "the chassis deflects and returns to its orientation; a path offset remains (Fig. 9)"
params: otbot1
model: forward
dt: 0.001
dynamics_dt: 0.001
integrator: rk4
initial:
  x: 0.0
  y: 0.0
  theta_p_deg: 0.0
  theta_c_deg: 180.0
  beta_deg: 90.0
command:
  trapezoid: {direction_deg: 0.0, speed: 1.2, duration: 6.6, ramp_fraction: 0.25}
impacts:
  - {start: 3.0, duration: 0.025, force: 4000.0, point: caster_fork, direction: chassis_left}
compensation:
  enabled: true
  gain: 2.0
