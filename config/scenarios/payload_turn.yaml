# The dynamic limiter's reference (issue 17): a payload that the platform's turn carries towards
# the support triangle's edge (docs/model.md#the-dynamic-limiter).
name: payload_turn
description: >-
  otbot1 carrying 120 kg 0.45 m off the platform's axis, its centre of mass 0.45 m high. The
  platform turns up to 2 rad/s while the robot pulls along +x at 0.3 m/s (1 s ramps, 3 s
  hold), ODE model. Turned far enough the payload stands outside the support triangle (a
  static margin of -0.12 m): without a limiter the robot lifts a wheel. The platform's velocity
  loop is retuned for the payload (its gains times the inertia ratio, 11.9): with the unloaded
  gains it is a lightly damped loop (damping 0.17 at 3.4 rad/s) that runs on past any stop the
  limiter commands (docs/model.md#the-dynamic-limiter).
paper: "beyond the paper (section 9's next step): no wheel may lift"
params: otbot1
model: ode
dt: 0.004
dynamics_dt: 0.001
initial:
  x: 0.0
  y: 0.0
  theta_p_deg: 0.0
  theta_c_deg: 149.0
  beta_deg: 0.0
payload: {mass: 120.0, x: 0.45, y: 0.0, height: 0.45, retune_platform_loop: true}
command:
  profile:                      # [t s, vx m/s, vy m/s, wp rad/s]
    - [0.0, 0.0, 0.0, 0.0]
    - [1.0, 0.3, 0.0, 2.0]
    - [4.0, 0.3, 0.0, 2.0]
    - [5.0, 0.0, 0.0, 0.0]
compensation:
  enabled: true
  gain: 2.0
