# A task-space setpoint, planner_node -> drive_node, one per 4 ms period.
# header.frame_id: odom (the velocity in the world) or base_link (in the platform's frame).
std_msgs/Header header
float64 x_dot        # velocity of the platform axis [m/s]
float64 y_dot        # [m/s]
float64 theta_p_dot  # platform turn rate [rad/s]
float64 omega        # turn rate of the path [rad/s] (CCW > 0): gamma_goal of eq. 22
