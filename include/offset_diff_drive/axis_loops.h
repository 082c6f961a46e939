// The motors' velocity loops as the PLC runs them (the forward model, the physics stand-in):
// per axis a PI loop on the rate error with the torque saturated at the motor's limit.
#pragma once

#include "offset_diff_drive/kinematics.h"

namespace odd {

/// The loops as velocity servos of one step, for a solver that evaluates the proportional term
/// at the step's end (physics::OdeRobot): per axis the torque
///   tau_i = clamp(gain_i (rate_i - w_i) + bias_i, -limit_i, limit_i)
/// with w_i the axis rate at the end of the step. A limit of 0 is an axis without power.
struct AxisServos {
  Vector3 rate = Vector3::Zero();   ///< the targets [rad/s]
  Vector3 gain = Vector3::Zero();   ///< kp [N m s/rad] (> 0 where powered)
  Vector3 bias = Vector3::Zero();   ///< ki times the integral [N m]
  Vector3 limit = Vector3::Zero();  ///< the motors' torque limits [N m]
};

class AxisLoops {
 public:
  /// The torques [N m] (left, right, platform) for the rate errors [rad/s] over a step of h
  /// [s]: tau = kp e + ki integral(e), clamped to the torque limits; the integral stops growing
  /// while saturated in the direction of the error (anti-windup). The error is the one at the
  /// step's start (explicit): stable while kp h / I < 2 for the axis' inertia I.
  Vector3 torque(const RobotParams& p, const Vector3& error, double h);

  /// The same loops with the proportional term taken at the step's end (implicit, stable for
  /// any inertia): the servos for the targets [rad/s] ...
  AxisServos servos(const RobotParams& p, const Vector3& target) const;
  /// ... and, after the step, the integral advanced by the error at its end [rad/s] over h [s],
  /// with the same anti-windup.
  void advance(const RobotParams& p, const Vector3& error, double h);

  void reset() { integral_.setZero(); }

 private:
  // integral += error h, per axis unless raw (the unclamped torque) is beyond the limit in the
  // error's direction.
  void integrate(const Vector3& raw, const Vector3& error, const Vector3& limit, double h);

  Vector3 integral_ = Vector3::Zero();
};

}  // namespace odd
