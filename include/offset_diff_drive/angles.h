// Planar angle and rotation helpers shared by the whole core library.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace odd {

using Vec2 = Eigen::Vector2d;

constexpr double kPi = 3.14159265358979323846;

/// Wraps an angle [rad] to (-pi, pi].
inline double wrapAngle(double a) {
  a = std::remainder(a, 2.0 * kPi);  // [-pi, pi]
  return a <= -kPi ? a + 2.0 * kPi : a;
}

constexpr double deg2rad(double d) {
  return d * kPi / 180.0;
}
constexpr double rad2deg(double r) {
  return r * 180.0 / kPi;
}

/// Unit vector at angle a [rad] from +x.
inline Vec2 unit(double a) {
  return Vec2(std::cos(a), std::sin(a));
}

/// v rotated counter-clockwise by a [rad] (eq. 18).
inline Vec2 rotate(const Vec2& v, double a) {
  const double c = std::cos(a), s = std::sin(a);
  return Vec2(c * v.x() - s * v.y(), s * v.x() + c * v.y());
}

/// v turned by +90 deg (counter-clockwise).
inline Vec2 perp(const Vec2& v) {
  return Vec2(-v.y(), v.x());
}

/// z component of the planar cross product a x b.
inline double cross(const Vec2& a, const Vec2& b) {
  return a.x() * b.y() - a.y() * b.x();
}

/// sin(u)/u, accurate near 0.
inline double sinc(double u) {
  return std::abs(u) < 1e-4 ? 1.0 - u * u / 6.0 : std::sin(u) / u;
}

/// (1 - cos u)/u, accurate near 0.
inline double cosc(double u) {
  return std::abs(u) < 1e-4 ? u / 2.0 - u * u * u / 24.0 : (1.0 - std::cos(u)) / u;
}

/// What an orientation quaternion (x, y, z, w), as a ROS message carries it, says of a heading
/// in the plane, by move_base's checks: finite, not of zero length (a message's default), and,
/// normalised, turning the z axis by 2.56 deg at most (its z component within 1e-3 of 1).
struct PlanarHeading {
  enum class Kind { kHeading, kZero, kNotFinite, kTilted };
  Kind kind = Kind::kZero;
  /// [rad] the heading of the rotated x axis, of any length or tilt (NaN when not finite, 0 for
  /// a zero quaternion).
  double yaw = 0.0;
  bool identity = false;  ///< exactly (0, 0, 0, 1): what nav_core's global planners leave
};

inline PlanarHeading planarHeading(double x, double y, double z, double w) {
  PlanarHeading h;
  h.identity = x == 0.0 && y == 0.0 && z == 0.0 && w == 1.0;
  // The rotated x axis' heading: atan2 of 2 (wz + xy) and w^2 + x^2 - y^2 - z^2, for any length.
  h.yaw = std::atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z);
  if (!(std::isfinite(x) && std::isfinite(y) && std::isfinite(z) && std::isfinite(w))) {
    h.kind = PlanarHeading::Kind::kNotFinite;
    h.yaw = std::nan("");
    return h;
  }
  const double n2 = x * x + y * y + z * z + w * w;
  if (n2 < 1e-6) return h;  // kZero
  // The rotated z axis' z component is 1 - 2 (x^2 + y^2) / |q|^2.
  h.kind = 2.0 * (x * x + y * y) / n2 > 1e-3 ? PlanarHeading::Kind::kTilted
                                             : PlanarHeading::Kind::kHeading;
  return h;
}

/// Why h is no heading, for a refusal ("goal refused: ..."); nullptr for a heading.
inline const char* headingProblem(const PlanarHeading& h) {
  switch (h.kind) {
    case PlanarHeading::Kind::kHeading:
      return nullptr;
    case PlanarHeading::Kind::kZero:
      return "its orientation is a zero quaternion, no heading (heading 0 is w = 1)";
    case PlanarHeading::Kind::kNotFinite:
      return "its orientation is not finite";
    case PlanarHeading::Kind::kTilted:
      break;
  }
  return "its orientation tilts the z axis (not a heading in the plane)";
}

}  // namespace odd
