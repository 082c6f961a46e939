# drive_node's parameters (loaded into its private namespace by the launch files; markers_node
# reads the same compensation_bands). Units: [s], [m/s], [rad/s], [rad/s^2].
period: 0.004                  # the command period, as the bridge's
cmd_vel_timeout: 0.5           # older cmd_vel brakes to zero; 0 disables
setpoint_timeout: 0.1          # older planner setpoints brake to zero
omega_filter: 0.1              # time constant of the cmd_vel turn-rate estimate; 0: none
omega_step: 0.5                # [rad] a larger change of direction between two cmd_vel is a step, not a turn
compensation_enabled: true     # eq. 25 in the compensation region
compensation_gain: 2.0         # k: 1 stops the drift, 2 mirrors it (eqs. 23/24)
# The compensation region: input directions, as offsets from pure pull relative to the chassis,
# where eq. 25 applies, by speed band. A band around pure pull, not the whole pull region: the
# correction turns the platform's path by up to k x the offset (docs/design.md#compensation-and-strategies).
compensation_bands:
  - {speed_min: 0.0, offset_min_deg: -25.0, offset_max_deg: 25.0}
compensation_hysteresis_deg: 10.0  # [0, 45]: once applied, kept this far outside the band, so
                                   # an error growing past the edge does not drop the correction
wheel_accel_max: 20.0          # each drive wheel
platform_accel_max: 10.0       # the platform joint
# wheel_speed_max, platform_speed_max: default to the parameter set's limits (at most those)
# The dynamic limiter: the command's step scaled by one factor so that the predicted motor
# torques, each contact's traction use and the tip-over margins (dynamic, and at rest after
# braking) keep these bounds, slowing down where the speed alone crosses them
# (docs/model.md#the-dynamic-limiter). chassis_state reports the prediction either way.
dynamic_limits: false
dynamic_torque_fraction: 0.9   # (0, 1] of the parameter set's wheel_torque_max, platform_torque_max
dynamic_traction_use_max: 0.8  # (0, 1] of mu times each contact's normal load
dynamic_margin_min: 0.02       # [m] [0, 0.5] kept (less only where the robot has less at rest)
dynamic_lookahead: 0.04        # [s] [0, 1] while the axes are held back by their limits, slow
                               # down where holding their rates this long crosses a bound
dynamic_loop_response: false   # hold each step to what the PLC's loops will do with it too
publish_rate: 50.0             # odom, tf, joint_states, chassis_state (at most one a period)
enable_odom_tf: true           # odom -> base_link
odom_frame: odom
base_frame: base_link
pose_covariance_diagonal: [0.001, 0.001, 1000000.0, 1000000.0, 1000000.0, 0.001]
twist_covariance_diagonal: [0.001, 0.001, 1000000.0, 1000000.0, 1000000.0, 0.001]
initial_caster_deg: -90.0      # the caster's assumed angle until it is measured or estimated
lcm_url: "udpm://239.255.76.67:7667?ttl=0"
