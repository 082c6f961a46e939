#include "offset_diff_drive/regions.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "offset_diff_drive/kinematics.h"

namespace odd {

std::optional<double> velocityAngle(double theta_c, const Vec2& v, double min_speed) {
  if (!(v.norm() >= min_speed)) return std::nullopt;  // also rejects NaN
  const Vec2 e1 = chassisAxis(theta_c), e2 = perp(e1);
  return wrapAngle(std::atan2(v.dot(e2), v.dot(e1)));
}

Region classify(double gamma, double tol) {
  if (!(tol >= 0.0 && tol < 1.0)) throw std::invalid_argument("classify: tol must be in [0, 1)");
  const double c = std::cos(gamma);
  if (c > tol) return Region::kPush;
  if (c < -tol) return Region::kPull;
  return Region::kNeutral;
}

double chassisTurnRate(double d1, double c, double gamma) {
  return c * std::sin(gamma) / d1;
}

double gammaRate(double d1, double c, double gamma) {
  return -chassisTurnRate(d1, c, gamma);
}

double turnRadius(double d1, double gamma) {
  const double s = std::sin(gamma);
  if (s == 0.0) return std::numeric_limits<double>::infinity();
  return -d1 / s;
}

}  // namespace odd
