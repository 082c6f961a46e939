// Kinematics of the offset-differential robot with its caster (paper section 3), under the
// conventions of docs/design.md#model-conventions (which correct the paper's sign errata in
// eqs. 3, 6 and 13: docs/design.md#the-papers-errata).
#pragma once

#include <Eigen/Core>

#include "offset_diff_drive/angles.h"
#include "offset_diff_drive/params.h"

namespace odd {

using Vector3 = Eigen::Vector3d;
using Vector5 = Eigen::Matrix<double, 5, 1>;
using Vector8 = Eigen::Matrix<double, 8, 1>;
using Matrix3 = Eigen::Matrix3d;
using Matrix53 = Eigen::Matrix<double, 5, 3>;
using Matrix58 = Eigen::Matrix<double, 5, 8>;

/// Indices of the generalised coordinates q (docs/design.md#model-conventions).
enum Coord : int { kAlphaL = 0, kAlphaR, kPhi, kX, kY, kThetaP, kBeta, kAlphaC };

/// Generalised coordinates q = (alpha_L, alpha_R, phi, x, y, theta_p, beta, alpha_c)
/// [rad, rad, rad, m, m, rad, rad, rad]; x, y, theta_p in the world frame.
struct Configuration {
  Vector8 q = Vector8::Zero();

  double thetaC() const { return q[kThetaP] - q[kPhi]; }  ///< chassis heading [rad] (eq. 1)
  Vec2 p() const { return Vec2(q[kX], q[kY]); }           ///< platform axis [m]
  double beta() const { return q[kBeta]; }

  /// A configuration from its pose; wheel and caster-wheel angles start at zero.
  static Configuration fromPose(double x, double y, double theta_p, double theta_c, double beta);
};

/// Positions of the robot's characteristic points in the world frame [m].
struct BodyPoints {
  Vec2 p;               ///< platform axis
  Vec2 axle;            ///< wheel-axle midpoint W
  Vec2 wheel_l;         ///< left wheel centre (its ground contact on flat ground)
  Vec2 wheel_r;         ///< right wheel centre
  Vec2 caster_joint;    ///< fork joint C
  Vec2 caster_contact;  ///< caster contact K
};

/// Chassis axis e1 (from W towards p) and its left normal e2.
inline Vec2 chassisAxis(double theta_c) {
  return unit(theta_c);
}
inline Vec2 chassisLeft(double theta_c) {
  return unit(theta_c + kPi / 2.0);
}
/// Caster fork direction f (from C towards K) and the caster's lateral direction g.
inline Vec2 casterFork(double theta_c, double beta) {
  return unit(theta_c + beta - kPi / 2.0);
}
inline Vec2 casterLateral(double theta_c, double beta) {
  return unit(theta_c + beta);
}

BodyPoints bodyPoints(const RobotParams& p, const Configuration& c);

/// J of eq. 9: (x_dot, y_dot, theta_p_dot) = J (alpha_L_dot, alpha_R_dot, phi_dot).
Matrix3 jacobian(const RobotParams& p, double theta_c);

/// J^-1 of eq. 12.
Matrix3 inverseJacobian(const RobotParams& p, double theta_c);

/// J_dir of eq. 13 (rows x, y, theta_p, beta, alpha_c), with the corrected caster row.
Matrix53 directJacobian(const RobotParams& p, double theta_c, double beta);

/// J_inv of eq. 15 (rows alpha_L, alpha_R, phi, beta, alpha_c) from the task-space twist.
Matrix53 augmentedInverseJacobian(const RobotParams& p, double theta_c, double beta);

/// Chassis heading from the wheel angles, eq. 10 [rad].
double chassisHeadingFromWheels(const RobotParams& p, double theta_c0, double alpha_l,
                                double alpha_r);

/// The 5x8 constraint matrix A(q) in physical form: rows are the left and right wheel rolling,
/// the axle lateral no-slip, the caster lateral no-slip and the caster rolling constraints, each
/// a velocity [m/s], so that a Lagrange multiplier is a contact force [N]. A q_dot = 0.
Matrix58 constraintMatrix(const RobotParams& p, const Configuration& c);

/// A_dot(q, q_dot) q_dot [m/s^2], the velocity-product term of the differentiated constraints
/// (A q_ddot + A_dot q_dot = 0).
Vector5 constraintBias(const RobotParams& p, const Configuration& c, const Vector8& qd);

/// The rates q_dot of all coordinates from the three axis rates (alpha_L, alpha_R, phi) [rad/s].
Vector8 ratesFromAxes(const RobotParams& p, const Configuration& c, const Vector3& axis_rates);

/// d/dt of ratesFromAxes with the axis rates held: the accelerations of all coordinates
/// [m/s^2, rad/s^2] when the axes turn at constant rates (zero for the axes themselves).
Vector8 heldRateAccelerations(const RobotParams& p, const Configuration& c,
                              const Vector3& axis_rates);

/// The three axis rates for a task-space twist (x_dot, y_dot, theta_p_dot) [m/s, m/s, rad/s].
Vector3 axesFromTwist(const RobotParams& p, double theta_c, const Vector3& twist);

/// Result of limiting a twist to the axis speed limits.
struct LimitedTwist {
  Vector3 twist;       ///< scaled twist (same direction as the request)
  Vector3 axis_rates;  ///< its axis rates [rad/s]
  double scale;        ///< applied factor in (0, 1]; 1 when within limits
};

/// The axes' speed limits of p: wheel, wheel, platform [rad/s].
Vector3 speedLimits(const RobotParams& p);
/// Axis rates within the speed limits exactly, for rates within them in exact arithmetic whose
/// rounding may pass one: limit / |rate| times the rate came out 6.000000000000001 rad/s, which
/// the PLC's side rejects as out of range.
Vector3 onSpeedLimits(const RobotParams& p, const Vector3& axis_rates);

/// Inverse kinematics with the wheel and platform speed limits of p applied by uniformly scaling
/// the twist, so the direction of motion (and the ratio of translation to rotation) is kept. The
/// rates are within the limits exactly (onSpeedLimits).
LimitedTwist limitTwist(const RobotParams& p, double theta_c, const Vector3& twist);

/// Advances c over dt [s] with the axis rates held constant, as the PLC does for one command
/// period. The chassis then moves on a circular arc, integrated exactly; the passive caster
/// angles (beta, alpha_c) follow their constraint ODE with RK4 on sub-steps of at most 0.05 rad.
Configuration stepAxes(const RobotParams& p, const Configuration& c, const Vector3& axis_rates,
                       double dt);

}  // namespace odd
