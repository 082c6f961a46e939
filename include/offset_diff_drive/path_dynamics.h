// The planner's speed along a path bounded by the robot's dynamics: at each point the largest
// speed, and the accelerations, whose demand (demand.h) keeps the drive's dynamic bounds, for the
// motion the strategies command: p along the path, the chassis at gamma_goal of the curvature
// from its direction (eq. 22: compensated), the platform's heading held, the caster trailing
// (docs/model.md#the-planners-speed-profile). A plan so timed is feasible before it starts, and
// drive_node's dynamic limiter has little left to do on it.
#pragma once

#include <functional>

#include "offset_diff_drive/compensation.h"
#include "offset_diff_drive/demand.h"
#include "offset_diff_drive/speed_profile.h"

namespace odd {

/// What bounds a planned speed beyond v_max and a_max (planner_node's dynamic_* parameters).
struct PathDynamics {
  RobotParams robot;
  DynamicBounds bounds;  ///< the profile keeps them when enabled
  Drive drive = Drive::kPull;
  double ds = 0.02;  ///< [m] the profile's samples along the path
  /// [-] in (0, 1]: the share of the torque and traction bounds a plan uses (its margin bound
  /// is divided by it), so that the small accelerations of the drive's own steps and the
  /// caster's swing where the curvature changes leave the limiter little to do. At 1, a plan on
  /// an arc at its speed limit has the limiter acting in most periods, by a fraction of a
  /// percent.
  double headroom = 0.95;
  /// The bounds a plan keeps: `bounds` with the headroom.
  DynamicBounds planned() const;
};

/// A point of a path as a strategy drives it: the chassis heading [rad] and the curvature the
/// chassis turns with [1/m] at arc length s [m].
struct DrivenPoint {
  double theta_c;
  double curvature;
};
using DrivenPath = std::function<DrivenPoint(double s)>;

/// The caster's steady trailing angle [rad] for the robot at c moving at axis rates nu [rad/s]
/// (not all zero): the stable zero of beta_dot, so that the fork keeps its angle to the chassis.
/// Throws std::invalid_argument when there is none (the swivel at rest).
double trailingCasterAngle(const RobotParams& p, const Configuration& c, const Vector3& nu);

/// The robot at a driven point: its configuration (p at the origin, the platform at theta_p
/// [rad], the caster trailing), and the axis rates per unit of path speed and their derivative
/// along the path, n [rad/m] and dn/ds [rad/m^2]: at path speed v and acceleration a the axes
/// turn at v n with accelerations a n + v^2 dn/ds.
struct DrivenState {
  Configuration c;
  Vector3 n = Vector3::Zero();
  Vector3 n_s = Vector3::Zero();
};
/// path(s) for s in [0, length] [m]; dn/ds by a difference of 0.1 mm inside [0, length].
DrivenState drivenState(const RobotParams& p, Drive drive, const DrivenPath& path, double s,
                        double length, double theta_p);

/// The speed profile along a driven path of `length` [m] from speed v0 [m/s] under v_max
/// [m/s] and a_max [m/s^2] and, when d.bounds.enabled, d.planned() at each sample: the
/// largest speed holding which (v^2 dn/ds) keeps them, by bisection to 1e-4 of v_max, and the
/// largest share of a_max speeding up and slowing down there (DemandAt::largestShare), at least
/// 1 % of each (where the dynamics allow no motion, the drive's limiter decides). Disabled, the
/// constant limits: TrapezoidalProfile's motion.
BoundedProfile dynamicProfile(const PathDynamics& d, const DrivenPath& path, double length,
                              double v0, double theta_p, double v_max, double a_max);

}  // namespace odd
