# planner_node's state, on every change and at 2 Hz.
uint8 IDLE = 0
uint8 DRIVING = 1
uint8 ARRIVED = 2
uint8 FAILED = 3     # reason says why (a goal not finite or in an unknown frame, stale odometry)
uint8 CANCELLED = 4  # move_base/cancel or ~cancel: braking to a stop

std_msgs/Header header
uint8 state
string reason
string strategy            # A (tangent arcs) or B (axle ICR)
float64 distance_to_goal   # [m]
float64 path_error         # distance from the reference path [m]
float64 yaw_error          # platform heading error to the goal [rad]
int32 replans              # strategy A's merges planned so far
float64 drive_fraction     # of the moving samples since the goal, the share in the drive
                           # direction's region (pull or push)
int32 drive_exits          # how often the chassis left that region while moving, since the goal
bool in_drive_region       # at the last moving sample
