# planner_node's parameters. Units: [m], [m/s], [m/s^2], [s], [rad], [rad/s].
strategy: A            # A: tangent arcs with replanning; B: axle ICR (paper section 5)
drive: pull            # pull (the paper's case) or push
v_max: 0.3
a_max: 0.3
period: 0.004          # one setpoint per bridge period
radius_margin: 1.5     # arcs not tighter than radius_margin x d1 (rule 2)
replan_period: 0.5     # strategy A
lookahead: 1.0         # strategy A's merge distance; B's join ahead on a path under the robot
ramp_length: 0.3       # strategy B's curvature ramps (at most the shorter segment at each junction)
xy_tolerance: 0.1
point_path_tolerance: 0.05  # a global planner's plan: thinned, and its corners rounded, within this
yaw_tolerance: 0.1
platform_rate_max: 0.5
odom_timeout: 0.25     # older odometry stops the robot
gamma_offset_max_deg: 15  # arcs no tighter than keeps gamma_goal within this of pure pull:
                          # inside drive_node's compensation band (+-25 deg), with margin
feedback_rate: 10      # [Hz] move_base action feedback
# The plans' speed profiles bounded by the robot's dynamics (with the payload drive_node
# assumes, from chassis_state): the largest speed and accelerations along each plan whose
# predicted motor torques, traction use and tip-over margin keep these bounds, with 5 % headroom
# for drive_node's own limiter (the same keys and ranges as drive_node's;
# docs/model.md#the-planners-speed-profile).
dynamic_limits: false
dynamic_torque_fraction: 0.9   # (0, 1] of the parameter set's wheel_torque_max, platform_torque_max
dynamic_traction_use_max: 0.8  # (0, 1] of mu times each contact's normal load
dynamic_margin_min: 0.02       # [m] [0, 0.5]
