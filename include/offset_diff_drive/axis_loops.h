// The motors' velocity loops as the PLC runs them (the forward model, the physics stand-in):
// per axis a PI loop on the rate error with the torque saturated at the motor's limit.
#pragma once

#include "offset_diff_drive/kinematics.h"

namespace odd {

class AxisLoops {
 public:
  /// The torques [N m] (left, right, platform) for the rate errors [rad/s] over a step of h
  /// [s]: tau = kp e + ki integral(e), clamped to the torque limits; the integral stops growing
  /// while saturated in the direction of the error (anti-windup).
  Vector3 torque(const RobotParams& p, const Vector3& error, double h);
  void reset() { integral_.setZero(); }

 private:
  Vector3 integral_ = Vector3::Zero();
};

}  // namespace odd
