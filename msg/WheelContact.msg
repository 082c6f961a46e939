# One wheel's contact with the floor in physics_node's last step (docs/physics.md).
string name               # left_wheel, right_wheel, caster_wheel
bool lifted               # no contact: the wheel is above the floor
geometry_msgs/Point point # on the floor under the wheel's centre, world frame [m]
float64 normal_force      # [N]
float64 rolling_force     # along the wheel's rolling direction [N]
float64 lateral_force     # across it [N]
float64 rolling_slip      # speed of the wheel's contact point along the rolling direction [m/s]
float64 lateral_slip      # and across it [m/s]
float64 mu_rolling        # the floor's friction there [-]
float64 mu_lateral        # [-]
float64 traction_use      # |horizontal force| / the friction it may have (> 1 cannot hold) [-]
