# Otbot mass properties used by the paper's simulations (its ref. 10):
# docs/design.md#parameter-sets.
# SI units throughout. The caster geometry and inertias are assumed (the paper gives only the
# caster masses).

# Geometry [m]
R: 0.10
d1: 0.25
d2: 0.40
d3: 0.04
d4: 0.35
Rc: 0.05

# Chassis
m_b: 105.0
I_b: 1.06458
x_g: 0.0

# Drive wheels (each)
m_w: 2.0714
I_w_ax: 1.0357e-2
I_w_rad: 5.61007e-3

# Platform
m_p: 21.94795
I_p: 2.22223

# Caster
m_cf: 0.5
I_cf: 1.0e-3
m_cw: 0.7
I_cw_ax: 8.75e-4
I_cw_rad: 4.4e-4

# Limits
wheel_speed_max: 30.0      # [rad/s]
platform_speed_max: 6.0    # [rad/s]
wheel_torque_max: 40.0     # [N m]
platform_torque_max: 20.0  # [N m]
mu: 0.8                    # [-]

# Viscous joint friction [N m s/rad] (the paper's simulations use none)
friction_wheel: 0.0
friction_platform: 0.0
friction_caster_fork: 0.0
friction_caster_wheel: 0.0

# Motor velocity loops of the forward model (torque saturated at the limits above)
wheel_kp: 30.0       # [N m s/rad]
wheel_ki: 300.0      # [N m/rad]
platform_kp: 30.0    # [N m s/rad]
platform_ki: 300.0   # [N m/rad]
