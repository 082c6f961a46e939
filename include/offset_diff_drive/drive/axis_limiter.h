// The drive's limits on how fast the command may change (acceleration and jerk, of each axis and
// of the body twist), applied by one factor on the command so that the direction of motion is
// kept: the robot's region and gamma depend on the ratio of the axes.
#pragma once

#include <array>
#include <cstdint>
#include <limits>

#include "offset_diff_drive/kinematics.h"

namespace odd::drive {

/// Which limit held the command back in a period (ChassisState.LIMIT_*, the same values).
enum class Bound : std::uint8_t {
  kNone = 0,
  kAxisSpeed = 1,   ///< a wheel's or the platform joint's speed limit
  kBodySpeed = 2,   ///< a limit of the body twist (forward, backward, lateral, turn rate)
  kAxisAccel = 3,
  kBodyAccel = 4,
  kAxisJerk = 5,
  kBodyJerk = 6,
  kTorque = 7,    ///< a motor's predicted torque (dynamic_limiter.h)
  kTraction = 8,  ///< a contact's predicted traction use
  kTipover = 9,   ///< the predicted dynamic tip-over margin
};
constexpr int kBoundCount = 10;
const char* toString(Bound b);

/// A quantity that is linear in the axis rates (an axis itself, or a component of the body
/// twist through the Jacobian): its rate is c . rates, its change per second bounded by accel
/// and the change of that by jerk (infinite: no bound).
struct RateRow {
  Vector3 c = Vector3::Zero();
  double accel = std::numeric_limits<double>::infinity();
  double jerk = std::numeric_limits<double>::infinity();
  Bound accel_bound = Bound::kAxisAccel, jerk_bound = Bound::kAxisJerk;
};

/// The rows of one period: the three axes and, where the body's limits are set, its twist.
struct RateLimits {
  std::array<RateRow, 6> rows{};
  int count = 0;
  void add(const RateRow& r) { rows[static_cast<std::size_t>(count++)] = r; }
};

struct AccelLimited {
  Vector3 rates = Vector3::Zero();  ///< the axis rates to command [rad/s]
  /// rates = scale x desired when the direction was kept: < 1 while accelerating towards the
  /// command, > 1 while braking down to it.
  double scale = 1.0;
  bool limited = false;         ///< a limit acted
  Bound acting = Bound::kNone;  ///< the one that decided (kNone when none acted)
  bool direction_kept = true;   ///< false while turning towards a new direction (see below)
  bool jerk_relaxed = false;    ///< no factor met the jerk limits too: only the accelerations
};

/// Limits the change from `previous` to `desired` axis rates [rad/s] over dt [s]: for each row,
/// |c . (rates - previous)| <= accel dt and |c . (rates - previous - accel_previous dt)| <=
/// jerk dt^2, accel_previous [rad/s^2] being the axes' acceleration of the period before (its
/// change over its own length, so that periods of different lengths compare). Where it can, it returns desired
/// scaled by one factor s >= 0, the nearest to 1 within the limits, so the direction of motion is
/// that of `desired`; a zero desire becomes the ramp that keeps the previous direction (s
/// multiplies previous then, nearest to 0). Where no factor meets the jerk limits as well, the
/// jerk limits give way (jerk_relaxed). Where no factor meets even the accelerations (the command
/// turned faster than the axes can follow), it steps from `previous` towards the reachable point
/// of desired's direction closest to it, as far as the accelerations allow: after a few periods
/// the direction is desired's again. Throws std::invalid_argument for non-finite input, a
/// non-positive bound or dt <= 0.
AccelLimited limitRates(const Vector3& desired, const Vector3& previous,
                        const Vector3& accel_previous, const RateLimits& limits, double dt);

/// The same with the per-axis accelerations alone, [rad/s^2] left, right, platform.
AccelLimited limitAxisAcceleration(const Vector3& desired, const Vector3& previous,
                                   const Vector3& accel_max, double dt);

/// The axis rows of a period: accelerations [rad/s^2] and jerks [rad/s^3] per axis.
RateLimits axisLimits(const Vector3& accel_max, const Vector3& jerk_max);

}  // namespace odd::drive
