#include "offset_diff_drive/axis_loops.h"

#include <algorithm>
#include <cmath>

#include "offset_diff_drive/demand.h"

namespace odd {
namespace {

Vector3 gains(const RobotParams& p) {
  return Vector3(p.wheel_kp, p.wheel_kp, p.platform_kp);
}

Vector3 integralGains(const RobotParams& p) {
  return Vector3(p.wheel_ki, p.wheel_ki, p.platform_ki);
}

}  // namespace

Vector3 AxisLoops::torque(const RobotParams& p, const Vector3& error, double h) {
  const Vector3 raw =
      gains(p).cwiseProduct(error) + integralGains(p).cwiseProduct(integral_ + error * h);
  const Vector3 limit = motorTorqueLimits(p);
  integrate(raw, error, limit, h);
  return raw.cwiseMax(-limit).cwiseMin(limit);
}

AxisServos AxisLoops::servos(const RobotParams& p, const Vector3& target) const {
  AxisServos s;
  s.rate = target;
  s.gain = gains(p);
  s.bias = integralGains(p).cwiseProduct(integral_);
  s.limit = motorTorqueLimits(p);
  return s;
}

void AxisLoops::advance(const RobotParams& p, const Vector3& error, double h) {
  integrate(gains(p).cwiseProduct(error) + integralGains(p).cwiseProduct(integral_), error,
            motorTorqueLimits(p), h);
}

void AxisLoops::integrate(const Vector3& raw, const Vector3& error, const Vector3& limit,
                          double h) {
  for (int i = 0; i < 3; ++i) {
    if (std::abs(raw[i]) <= limit[i] || raw[i] * error[i] < 0.0) integral_[i] += error[i] * h;
  }
}

}  // namespace odd
