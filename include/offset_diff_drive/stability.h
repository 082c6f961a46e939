// Lateral (tip-over) stability: statically, paper section 6.1; in motion, the zero-moment point
// of gravity and the bodies' inertial forces (docs/model.md#load-transfer-and-the-zero-moment-point).
#pragma once

#include <array>

#include "offset_diff_drive/kinematics.h"

namespace odd {

constexpr double kGravity = 9.81;  ///< [m/s^2]

/// The support triangle and the point the ground's resultant normal force passes through,
/// world frame [m].
struct Support {
  std::array<Vec2, 3> triangle;  ///< left wheel, right wheel and caster contacts
  Vec2 com;                      ///< ground projection of the centre of mass
  /// Zero-moment point: where gravity and the inertial forces together meet the floor. It is
  /// the centre of mass at rest and at constant velocity (support()); dynamicSupport() moves it.
  Vec2 zmp;

  /// Signed distances from the zero-moment point to the edges [m] (wheel to wheel, right wheel
  /// to caster, caster to left wheel); positive inside.
  std::array<double, 3> edgeDistances() const;
  /// The nearest edge's: negative when the robot would tip over (statically: the centre of
  /// mass').
  double tipoverMargin() const;
  /// Share of the weight each contact carries [-] (barycentric coordinates of the zero-moment
  /// point; they sum to 1, and one is negative when the robot would tip).
  std::array<double, 3> loadShares() const;
};

/// The bodies as point masses: the chassis at p + x_g e1, the wheels at their centres, the
/// platform on its axis, the caster fork halfway from its swivel C to the caster wheel at K, and
/// the payload at (payload_x, payload_y) in the platform frame, which turns with theta_p.
enum MassBody : int {
  kChassisBody = 0,
  kLeftWheelBody,
  kRightWheelBody,
  kPlatformBody,
  kCasterForkBody,
  kCasterWheelBody,
  kPayloadBody,
  kMassBodyCount
};

struct MassPoint {
  Vec2 at;        ///< ground projection, world frame [m]
  double height;  ///< above the floor [m] (the parameter set's h_*, R and Rc)
  double mass;    ///< [kg]
};
using MassPoints = std::array<MassPoint, kMassBodyCount>;
using MassAccelerations = std::array<Vec2, kMassBodyCount>;

MassPoints massPoints(const RobotParams& p, const Configuration& c);

/// The horizontal accelerations [m/s^2] of the mass points for the rates qd and accelerations
/// qdd of the coordinates (d/dt of J q_dot: J q_ddot plus the centripetal terms).
MassAccelerations massAccelerations(const RobotParams& p, const Configuration& c,
                                    const Vector8& qd, const Vector8& qdd);

/// The support of configuration c at rest: the zero-moment point is the centre of mass.
Support support(const RobotParams& p, const Configuration& c);

/// The support in motion: zmp = sum_i m_i (g x_i - h_i a_i) / (g sum_i m_i), the moment balance
/// about the floor of gravity and the bodies' inertial forces -m_i a_i at their heights. It
/// leaves out the vertical accelerations and the change of the bodies' angular momentum about
/// horizontal axes (the wheels' spin turned by the chassis' yaw), as a planar model must. With
/// qd = qdd = 0 it is support(p, c).
Support dynamicSupport(const RobotParams& p, const Configuration& c, const Vector8& qd,
                       const Vector8& qdd);

/// dynamicSupport at c and qd for any q_ddot, the body points computed once (DemandAt's
/// predictions): the zero-moment point is affine in q_ddot (the mass accelerations are),
/// zmp = at_rest_accel.zmp + zmp_slope q_ddot.
struct SupportMap {
  Support at_rest_accel;                  ///< dynamicSupport(p, c, qd, 0)
  Eigen::Matrix<double, 2, 8> zmp_slope;  ///< [m per unit of q_ddot]
};
SupportMap dynamicSupportMap(const RobotParams& p, const Configuration& c, const Vector8& qd);

/// Ground projection of the centre of mass [m] (support(p, c).com).
Vec2 centreOfMass(const RobotParams& p, const Configuration& c);

/// Static tip-over margin [m] (support(p, c).tipoverMargin()).
double tipoverMargin(const RobotParams& p, const Configuration& c);

}  // namespace odd
