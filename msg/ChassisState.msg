# Why the robot does what it does, at one instant (drive_node, at ~publish_rate). Angles [rad]
# (gamma from the chassis axis e1 to a velocity, docs/design.md#model-conventions), speeds [m/s],
# rates [rad/s]; velocities in odom unless said otherwise. markers_node draws it (live or from a
# bag).

int8 REGION_PULL = -1     # cos(gamma) < 0: wheels ahead of the platform axis (unstable)
int8 REGION_NEUTRAL = 0   # cos(gamma) = 0, or not moving
int8 REGION_PUSH = 1      # cos(gamma) > 0: wheels behind (stable)

uint8 COMPENSATION_APPLIED = 0           # eq. 25 applied
uint8 COMPENSATION_TURN_TOO_TIGHT = 1    # applied, gamma_goal saturated at neutral steering
uint8 COMPENSATION_DISABLED = 2
uint8 COMPENSATION_STOPPED = 3           # input below the minimum speed: passed unchanged
uint8 COMPENSATION_OUTSIDE_REGION = 4    # input direction outside the compensation region

uint8 SOURCE_NONE = 0      # no fresh input: commanding zero
uint8 SOURCE_CMD_VEL = 1
uint8 SOURCE_SETPOINT = 2

int8 BRIDGE_NO_STATUS = -1  # no bridge_status_t received for 3 s; else bridge_status_t.STATE_*

uint8 LIMIT_NONE = 0         # no limit held the command back
uint8 LIMIT_AXIS_SPEED = 1   # a wheel's or the platform joint's speed limit
uint8 LIMIT_BODY_SPEED = 2   # a limit of the body twist (forward, backward, lateral, turn rate)
uint8 LIMIT_AXIS_ACCEL = 3
uint8 LIMIT_BODY_ACCEL = 4
uint8 LIMIT_AXIS_JERK = 5
uint8 LIMIT_BODY_JERK = 6
uint8 LIMIT_TORQUE = 7       # the dynamic limiter (~dynamic_limits): a motor's predicted torque
uint8 LIMIT_TRACTION = 8     # a contact's predicted traction use
uint8 LIMIT_TIPOVER = 9      # the predicted dynamic tip-over margin

std_msgs/Header header       # frame_id base_link
# The odometry of the period odom has too, so that planner_node reads the robot's pose, platform
# joint and velocity from one message:
geometry_msgs/Point position # base_link's origin, the platform axis, in odom [m] (odom's; z = 0)
float64 theta_p              # platform heading in odom [rad], odom's yaw, in (-pi, pi]
geometry_msgs/Twist measured # the odometry's velocity over its window: linear.x/y of the platform
                             # axis in odom [m/s] (odom's twist is in base_link), angular.z =
                             # theta_p_dot
float64 phi                  # platform joint, measured [rad]
float64 chassis_yaw          # chassis heading relative to the platform, theta_c - theta_p [rad]
float64 theta_c              # chassis heading in odom [rad]
float64 beta                 # caster fork angle from the chassis [rad]
bool beta_measured           # true: the PLC's encoder; false: estimated from the caster constraint
float64 gamma_in             # of the input velocity (the command before compensation)
float64 gamma_out            # of the output velocity (after compensation)
float64 gamma_goal           # eq. 22 for the input's path turn rate
float64 gamma_err            # wrap(gamma_in - gamma_goal); with COMPENSATION_STOPPED (no input
                             # velocity, so no gamma) gamma_in 0, gamma_goal pi and gamma_err 0
float64 gamma_measured       # of the measured velocity of the platform axis
int8 region                  # of the output velocity: REGION_*
int8 region_measured         # of the measured velocity
uint8 compensation           # COMPENSATION_*
uint8 source                 # SOURCE_*
float64 speed                # |output velocity| [m/s]
float64 speed_measured       # |measured velocity| [m/s]
geometry_msgs/Twist input    # selected command: linear.x/y in odom [m/s], angular.z = theta_p_dot
geometry_msgs/Twist output   # after compensation and limits, as commanded
float64 limit_scale          # output = limit_scale x input: < 1 held back by the speed or
                             # acceleration limits, > 1 while braking down to it (1: neither)
bool direction_kept          # false while the acceleration limit turns towards a new direction
uint8 limit                  # LIMIT_*: which limit decided the command in this period
float64[3] axis_rates_commanded   # left wheel, right wheel, platform joint [rad/s]
float64[3] axis_rates_measured    # from the PLC's encoders [rad/s]
float64 tipover_margin       # static tip-over margin of the centre of mass [m] (< 0: tips)
# What the command asks of the robot, by the inverse dynamics at the odometry's configuration
# (docs/model.md#the-dynamic-limiter), whether or not the dynamic limiter is on:
bool dynamic_limits          # the dynamic limiter is on
bool dynamic_slowing         # holding the speed alone would cross a bound: slowing down
float64[3] torque_predicted  # left wheel, right wheel, platform [N m]
float64[3] traction_use_predicted  # |F| / (mu N): left wheel, right wheel, caster [-] (inf: N <= 0)
float64 tipover_margin_dynamic     # of the zero-moment point [m] (< 0: a wheel lifts)
float64 tipover_margin_at_stop     # static, where braking now ends (at the axes' deceleration as far as the torque bound allows) [m]
geometry_msgs/Point zmp      # the zero-moment point in base_link [m] (z = 0)
float64 payload_mass         # the payload the drive assumes [kg] (~set_payload)
geometry_msgs/Point payload  # its centre of mass in base_link [m] (z: its height above the floor)
bool enabled                 # the drive is enabled (~enable)
int8 bridge_state            # BRIDGE_NO_STATUS or bridge_status_t.STATE_*
