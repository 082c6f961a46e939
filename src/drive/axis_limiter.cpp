#include "offset_diff_drive/drive/axis_limiter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace odd::drive {

AccelLimited limitAxisAcceleration(const Vector3& desired, const Vector3& previous,
                                   const Vector3& accel_max, double dt) {
  if (!desired.allFinite() || !previous.allFinite() || !(dt > 0.0) || !std::isfinite(dt) ||
      !(accel_max.minCoeff() > 0.0) || !accel_max.allFinite()) {
    throw std::invalid_argument(
        "limitAxisAcceleration: needs finite rates, accel_max > 0 and dt > 0");
  }
  const Vector3 step = accel_max * dt;  // the largest change per axis [rad/s]
  AccelLimited out;
  if (((desired - previous).array().abs() <= step.array()).all()) {
    out.rates = desired;
    return out;
  }
  out.limited = true;
  // The s >= 0 with |s desired_i - previous_i| <= step_i for every axis: an interval. s < 1
  // while accelerating towards the command, s > 1 while braking down to it.
  double lo = 0.0, hi = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    if (desired[i] == 0.0) {
      if (std::abs(previous[i]) > step[i]) lo = 1.0, hi = 0.0;  // no s helps this axis
      continue;
    }
    double a = (previous[i] - step[i]) / desired[i], b = (previous[i] + step[i]) / desired[i];
    if (a > b) std::swap(a, b);
    lo = std::max(lo, a);
    hi = std::min(hi, b);
  }
  if (lo <= hi) {
    out.scale = std::clamp(1.0, lo, hi);  // as near the command as the limits allow
    out.rates = out.scale * desired;
    return out;
  }
  // None: the point s desired closest to previous in the limits' metric (a convex function of
  // s, minimised by golden-section search), reached as far as one period allows.
  auto excess = [&](double s) {
    return ((s * desired - previous).array().abs() / step.array()).maxCoeff();
  };
  const double r = 0.5 * (std::sqrt(5.0) - 1.0);
  double a = 0.0, b = 1.0;
  for (int k = 0; k < 60; ++k) {
    const double c = b - r * (b - a), d = a + r * (b - a);
    if (excess(c) <= excess(d)) {
      b = d;
    } else {
      a = c;
    }
  }
  const double s = 0.5 * (a + b);
  const Vector3 target = s * desired;
  out.rates = previous + (target - previous) / std::max(excess(s), 1.0);
  out.scale = s;
  // Kept when the step lies along the command (or, for a zero command, along the motion).
  const Vector3 along = desired.norm() > 0.0 ? desired : previous;
  out.direction_kept = out.rates.norm() == 0.0 ||
                       (out.rates.normalized() - along.normalized()).cwiseAbs().maxCoeff() < 1e-9;
  return out;
}

}  // namespace odd::drive
