// The dynamic limiter, after the kinematic one (axis_limiter.h): each period it predicts with the
// inverse dynamics what the step from the previous axis rates to the limited ones asks of the
// motors, of friction and of the support (normal loads and tip-over margin with the load transfer
// of the accelerations), and scales the step by one factor where a bound would be crossed, so the
// direction of motion is kept (docs/model.md#the-dynamic-limiter).
#pragma once

#include <array>

#include "offset_diff_drive/drive/axis_limiter.h"
#include "offset_diff_drive/dynamics.h"

namespace odd::drive {

/// The bounds the dynamic limiter keeps (drive_node's dynamic_* parameters).
struct DynamicBounds {
  bool enabled = false;          ///< dynamic_limits
  double torque_fraction = 0.9;  ///< [-] of wheel_torque_max and platform_torque_max, (0, 1]
  double traction_use = 0.8;     ///< [-] of each contact's mu N, (0, 1]
  double margin = 0.02;          ///< [m] dynamic tip-over margin kept, [0, 0.5]
  void validate() const;         ///< ConfigError naming drive_node's key
};

/// What a motion asks of the robot at one instant (rigid contacts, docs/model.md).
struct DynamicDemand {
  Vector3 torque = Vector3::Zero();      ///< [N m] left wheel, right wheel, platform
  std::array<double, 3> normal{};        ///< [N] left, right, caster, with the load transfer
  std::array<double, 3> traction_use{};  ///< [-] |F| / (mu N) per contact (+inf where N <= 0)
  double traction_use_max = 0.0;         ///< [-]
  double margin = 0.0;                   ///< [m] dynamic tip-over margin (of the zero-moment point)
  Vec2 zmp = Vec2::Zero();               ///< [m] zero-moment point, world frame
};

/// The demand of the axis accelerations [rad/s^2] from the axis rates nu [rad/s] at c, with the
/// parameter set's joint friction. Throws std::invalid_argument on non-finite input.
DynamicDemand predictDemand(const RobotParams& p, const Configuration& c, const Vector3& nu,
                            const Vector3& axis_accel);

struct DynamicLimited {
  Vector3 rates = Vector3::Zero();  ///< the axis rates to command [rad/s]
  /// rates = previous + scale (limited - previous): 1 when no bound acts, 0 while slowing (the
  /// step is replaced then).
  double scale = 1.0;
  bool limited = false;         ///< a bound acted
  Bound acting = Bound::kNone;  ///< kTorque, kTraction or kTipover (kNone when none acted)
  /// Holding the rates already crosses a bound (the speed is the cause: centripetal and Coriolis
  /// terms in a turn, a payload high up): the rates come down at the axes' deceleration.
  bool slowing = false;
  DynamicDemand demand;  ///< of the rates returned
};

/// Limits the step from `previous` to `limited` axis rates [rad/s] over dt [s] at configuration
/// c (the odometry's estimate) so that the predicted demand keeps the bounds: the largest scale
/// in [0, 1] of the step that does (to 1e-6), the step unchanged (scale 1, the same numbers) when
/// it keeps them already. When even scale 0 does not, the rates are brought down along their
/// own direction at accel_max [rad/s^2] per axis (slowing). Throws std::invalid_argument on
/// non-finite input or dt <= 0.
DynamicLimited limitDynamics(const RobotParams& p, const Configuration& c, const Vector3& previous,
                             const Vector3& limited, const Vector3& accel_max, double dt,
                             const DynamicBounds& b);

}  // namespace odd::drive
