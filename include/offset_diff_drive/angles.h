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

}  // namespace odd
