// The drive's acceleration limit on the three axis rates, applied so that the direction of
// motion is kept (the robot's region and gamma depend on the ratio of the axes).
#pragma once

#include "offset_diff_drive/kinematics.h"

namespace odd::drive {

struct AccelLimited {
  Vector3 rates;        ///< the axis rates to command [rad/s]
  /// rates = scale x desired when the direction was kept: < 1 while accelerating towards the
  /// command, > 1 while braking down to it.
  double scale = 1.0;
  bool limited = false;         ///< the acceleration limit acted
  bool direction_kept = true;   ///< false while turning towards a new direction (see below)
};

/// Limits the change from `previous` to `desired` axis rates [rad/s] to accel_max [rad/s^2] x
/// dt [s] per axis. Where it can, it returns desired scaled by one factor s >= 0, the nearest
/// to 1 within the limits, so the direction of motion is that of `desired`; a zero desire
/// becomes the ramp that keeps the previous direction. Where no such s exists (the command
/// turned faster than the axes can follow), it steps from `previous` towards the reachable
/// point of desired's direction closest to it, as far as the limits allow: after a few periods
/// the direction is desired's again. Throws std::invalid_argument for non-finite input,
/// accel_max <= 0 or dt <= 0.
AccelLimited limitAxisAcceleration(const Vector3& desired, const Vector3& previous,
                                   const Vector3& accel_max, double dt);

}  // namespace odd::drive
