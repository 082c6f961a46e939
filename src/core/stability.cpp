#include "offset_diff_drive/stability.h"

#include <algorithm>
#include <limits>

namespace odd {

Support support(const RobotParams& p, const Configuration& c) {
  const BodyPoints b = bodyPoints(p, c);
  const Vec2 chassis = b.p + (p.x_g / p.d1) * (b.p - b.axle);   // p + x_g e1
  const Vec2 fork = 0.5 * (b.caster_joint + b.caster_contact);  // C + (d3/2) f
  const Vec2 payload = b.p + rotate(Vec2(p.payload_x, p.payload_y), c.q[kThetaP]);
  const Vec2 weighted = p.m_b * chassis + p.m_w * (b.wheel_l + b.wheel_r) + p.m_p * b.p +
                        p.m_cf * fork + p.m_cw * b.caster_contact + p.payload_mass * payload;
  return {{b.wheel_l, b.wheel_r, b.caster_contact}, weighted / p.totalMass()};
}

double Support::tipoverMargin() const {
  // Orientation of the triangle, so that "inside" is positive whatever the vertex order.
  const double orient =
      cross(triangle[1] - triangle[0], triangle[2] - triangle[0]) > 0.0 ? 1.0 : -1.0;
  double margin = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    const Vec2 a = triangle[i], e = triangle[(i + 1) % 3] - a;
    margin = std::min(margin, orient * cross(e, com - a) / e.norm());
  }
  return margin;
}

std::array<double, 3> Support::loadShares() const {
  const std::array<Vec2, 3>& t = triangle;
  const double area = cross(t[1] - t[0], t[2] - t[0]);
  return {cross(t[1] - com, t[2] - com) / area, cross(t[2] - com, t[0] - com) / area,
          cross(t[0] - com, t[1] - com) / area};
}

Vec2 centreOfMass(const RobotParams& p, const Configuration& c) {
  return support(p, c).com;
}

double tipoverMargin(const RobotParams& p, const Configuration& c) {
  return support(p, c).tipoverMargin();
}

}  // namespace odd
