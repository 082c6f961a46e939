# planner_node's state, on every change and at 2 Hz.
uint8 IDLE = 0
uint8 DRIVING = 1
uint8 ARRIVED = 2
uint8 FAILED = 3     # reason says why (no path meets the radius rule, stale odometry, ...)

std_msgs/Header header
uint8 state
string reason
string strategy            # A (tangent arcs) or B (axle ICR)
float64 distance_to_goal   # [m]
float64 path_error         # distance from the reference path [m]
float64 yaw_error          # platform heading error to the goal [rad]
int32 replans              # strategy A's merges planned so far
