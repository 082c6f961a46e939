#include "offset_diff_drive/stability.h"

#include <algorithm>
#include <limits>

namespace odd {

namespace {

std::array<Vec2, 3> triangleOf(const BodyPoints& b) {
  return {b.wheel_l, b.wheel_r, b.caster_contact};
}

Vec2 centreOfMassOf(const RobotParams& p, const Configuration& c, const BodyPoints& b) {
  const Vec2 chassis = b.p + (p.x_g / p.d1) * (b.p - b.axle);   // p + x_g e1
  const Vec2 fork = 0.5 * (b.caster_joint + b.caster_contact);  // C + (d3/2) f
  const Vec2 payload = b.p + rotate(Vec2(p.payload_x, p.payload_y), c.q[kThetaP]);
  const Vec2 weighted = p.m_b * chassis + p.m_w * (b.wheel_l + b.wheel_r) + p.m_p * b.p +
                        p.m_cf * fork + p.m_cw * b.caster_contact + p.payload_mass * payload;
  return weighted / p.totalMass();
}

}  // namespace

std::array<Vec2, 3> supportTriangle(const RobotParams& p, const Configuration& c) {
  return triangleOf(bodyPoints(p, c));
}

Vec2 centreOfMass(const RobotParams& p, const Configuration& c) {
  return centreOfMassOf(p, c, bodyPoints(p, c));
}

double tipoverMargin(const RobotParams& p, const Configuration& c) {
  const BodyPoints b = bodyPoints(p, c);
  const std::array<Vec2, 3> tri = triangleOf(b);
  const Vec2 g = centreOfMassOf(p, c, b);
  // Orientation of the triangle, so that "inside" is positive whatever the vertex order.
  const double orient = cross(tri[1] - tri[0], tri[2] - tri[0]) > 0.0 ? 1.0 : -1.0;
  double margin = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    const Vec2 a = tri[i], e = tri[(i + 1) % 3] - a;
    margin = std::min(margin, orient * cross(e, g - a) / e.norm());
  }
  return margin;
}

}  // namespace odd
