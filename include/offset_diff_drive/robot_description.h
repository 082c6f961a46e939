// The robot description (URDF) generated from a parameter set: one source of truth for the
// geometry and the mass properties (Debian's ROS has no xacro). `oddrive urdf PARAMS.yaml`
// prints it; the launch files load it with `command=`.
#pragma once

#include <string>

#include "offset_diff_drive/params.h"

namespace odd {

/// Joint names, as drive_node publishes them in joint_states.
constexpr const char* kLeftWheelJoint = "left_wheel_joint";    ///< alpha_L about the axle (+y)
constexpr const char* kRightWheelJoint = "right_wheel_joint";  ///< alpha_R
/// phi: the chassis turns by -phi relative to the platform (base_link), so the joint's axis is
/// -z and its position is phi itself.
constexpr const char* kPlatformJoint = "platform_joint";
constexpr const char* kCasterSwivelJoint = "caster_swivel_joint";  ///< beta about +z
constexpr const char* kCasterWheelJoint = "caster_wheel_joint";    ///< alpha_c

/// Link frames: base_link is the platform, its origin on the floor under the platform axis;
/// "chassis" has its origin there too with x along e1 (from the wheel axle towards p).
constexpr const char* kChassisFrame = "chassis";

/// Dimensions the paper does not give, used only to draw the robot [m]: the widths of the wheels,
/// the heights of the chassis box and the platform disc. The heights of the bodies are the
/// parameter set's (h_chassis, h_platform, ...).
struct DrawingDefaults {
  double wheel_width = 0.05;
  double caster_wheel_width = 0.03;
  double chassis_height = 0.10;
  double platform_thickness = 0.04;
};

/// The height [m] of the drawn model's highest point (the platform disc's top, or the payload's),
/// so that what is drawn over the robot can lie above it.
double robotTop(const RobotParams& p, const DrawingDefaults& d = {});

/// A plain URDF: base_link (the platform, and the payload when there is one), the chassis on
/// the platform joint, both wheels, the caster fork and the caster wheel, at the parameter set's
/// dimensions with its masses and inertias (yaw inertias as given; the other two axes of a flat
/// body as half the yaw inertia, the perpendicular-axis theorem for a thin plate).
std::string robotDescription(const RobotParams& p, const DrawingDefaults& d = {});

}  // namespace odd
