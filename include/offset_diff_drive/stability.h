// Static lateral (tip-over) stability, paper section 6.1.
#pragma once

#include <array>

#include "offset_diff_drive/kinematics.h"

namespace odd {

/// The support triangle: the two drive-wheel contacts and the caster contact [m], world frame.
std::array<Vec2, 3> supportTriangle(const RobotParams& p, const Configuration& c);

/// Ground projection of the centre of mass [m]: chassis at p + x_g e1, wheels at their centres,
/// platform on its axis, caster fork at C + (d3/2) f, caster wheel at K, and the payload at
/// (payload_x, payload_y) in the platform frame, which turns with theta_p.
Vec2 centreOfMass(const RobotParams& p, const Configuration& c);

/// Static tip-over margin [m]: signed distance from the centre of mass to the nearest edge of
/// the support triangle; positive inside, negative when the robot would tip over.
double tipoverMargin(const RobotParams& p, const Configuration& c);

}  // namespace odd
