// Static lateral (tip-over) stability, paper section 6.1.
#pragma once

#include <array>

#include "offset_diff_drive/kinematics.h"

namespace odd {

/// The support triangle and the ground projection of the centre of mass, world frame [m].
struct Support {
  std::array<Vec2, 3> triangle;  ///< left wheel, right wheel and caster contacts
  Vec2 com;                      ///< centre of mass

  /// Signed distance from the centre of mass to the nearest edge [m]; positive inside,
  /// negative when the robot would tip over.
  double tipoverMargin() const;
  /// Share of the weight each contact carries statically [-] (barycentric coordinates of the
  /// centre of mass; they sum to 1, and one is negative when the robot would tip).
  std::array<double, 3> loadShares() const;
};

/// The support of configuration c. The centre of mass weighs the chassis at p + x_g e1, the wheels
/// at their centres, the platform on its axis, the caster fork at C + (d3/2) f, the caster wheel
/// at K, and the payload at (payload_x, payload_y) in the platform frame, which turns with theta_p.
Support support(const RobotParams& p, const Configuration& c);

/// Ground projection of the centre of mass [m] (support(p, c).com).
Vec2 centreOfMass(const RobotParams& p, const Configuration& c);

/// Static tip-over margin [m] (support(p, c).tipoverMargin()).
double tipoverMargin(const RobotParams& p, const Configuration& c);

}  // namespace odd
