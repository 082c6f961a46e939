// Private: the configuration-dependent unit vectors, computed once per evaluation and shared by
// the constraint matrix, its derivative and the mass matrix.
#pragma once

#include "offset_diff_drive/kinematics.h"

namespace odd {

struct Frame {
  Vec2 e1, e2;    ///< chassis axis and its left normal
  Vec2 g, f;      ///< caster lateral and fork directions
  double sb, cb;  ///< sin(beta), cos(beta)

  static Frame at(double theta_c, double beta) {
    Frame fr;
    fr.e1 = chassisAxis(theta_c);
    fr.e2 = perp(fr.e1);
    fr.sb = std::sin(beta);
    fr.cb = std::cos(beta);
    fr.g = fr.cb * fr.e1 + fr.sb * fr.e2;  // unit(theta_c + beta)
    fr.f = -perp(fr.g);
    return fr;
  }
  static Frame of(const Configuration& c) { return at(c.thetaC(), c.beta()); }
};

/// The functions of kinematics.h of the same names, from a precomputed frame.
Matrix58 constraintMatrix(const RobotParams& p, const Frame& fr);
Vector5 constraintBias(const RobotParams& p, const Frame& fr, const Vector8& qd);
Matrix53 directJacobian(const RobotParams& p, const Frame& fr);
Vector8 heldRateAccelerations(const RobotParams& p, const Frame& fr, const Vector3& axis_rates);

}  // namespace odd
