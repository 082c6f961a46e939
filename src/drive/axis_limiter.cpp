#include "offset_diff_drive/drive/axis_limiter.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace odd::drive {

const char* toString(Bound b) {
  switch (b) {
    case Bound::kNone:
      return "none";
    case Bound::kAxisSpeed:
      return "axis speed";
    case Bound::kBodySpeed:
      return "body speed";
    case Bound::kAxisAccel:
      return "axis acceleration";
    case Bound::kBodyAccel:
      return "body acceleration";
    case Bound::kAxisJerk:
      return "axis jerk";
    case Bound::kBodyJerk:
      return "body jerk";
    case Bound::kTorque:
      return "torque";
    case Bound::kTraction:
      return "traction";
    case Bound::kTipover:
      return "tip-over";
  }
  return "unknown";
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The factors s that keep |s a - b| <= m, narrowing [lo, hi]; which bound decided each end.
struct Interval {
  double lo = 0.0, hi = kInf;
  Bound lo_by = Bound::kNone, hi_by = Bound::kNone;
  bool empty() const { return !(lo <= hi); }
  void narrow(double a, double b, double m, Bound by) {
    if (!std::isfinite(m)) return;
    if (a == 0.0) {
      if (std::abs(b) > m) lo = 1.0, hi = 0.0, lo_by = hi_by = by;  // no s helps
      return;
    }
    double x = (b - m) / a, y = (b + m) / a;
    if (x > y) std::swap(x, y);
    if (x > lo) lo = x, lo_by = by;
    if (y < hi) hi = y, hi_by = by;
  }
};

Interval feasible(const Vector3& dir, const Vector3& previous, const Vector3& accel_previous,
                  const RateLimits& limits, double dt, bool with_jerk) {
  Interval iv;
  for (int k = 0; k < limits.count; ++k) {
    const RateRow& r = limits.rows[static_cast<std::size_t>(k)];
    const double a = r.c.dot(dir), p = r.c.dot(previous);
    iv.narrow(a, p, r.accel * dt, r.accel_bound);
    if (with_jerk) iv.narrow(a, p + r.c.dot(accel_previous) * dt, r.jerk * dt * dt, r.jerk_bound);
  }
  return iv;
}

bool within(const Vector3& rates, const Vector3& previous, const Vector3& accel_previous,
            const RateLimits& limits, double dt) {
  for (int k = 0; k < limits.count; ++k) {
    const RateRow& r = limits.rows[static_cast<std::size_t>(k)];
    const double change = r.c.dot(rates - previous);
    if (std::abs(change) > r.accel * dt) return false;
    if (std::abs(change - r.c.dot(accel_previous) * dt) > r.jerk * dt * dt) return false;
  }
  return true;
}

}  // namespace

RateLimits axisLimits(const Vector3& accel_max, const Vector3& jerk_max) {
  RateLimits l;
  for (int i = 0; i < 3; ++i) {
    RateRow r;
    r.c = Vector3::Unit(i);
    r.accel = accel_max[i];
    r.jerk = jerk_max[i];
    l.add(r);
  }
  return l;
}

AccelLimited limitRates(const Vector3& desired, const Vector3& previous,
                        const Vector3& accel_previous, const RateLimits& limits, double dt) {
  bool bounds_ok = true;
  for (int k = 0; k < limits.count; ++k) {
    const RateRow& r = limits.rows[static_cast<std::size_t>(k)];
    bounds_ok = bounds_ok && r.c.allFinite() && r.accel > 0.0 && r.jerk > 0.0;
  }
  if (!desired.allFinite() || !previous.allFinite() || !accel_previous.allFinite() || !(dt > 0.0) ||
      !std::isfinite(dt) || !bounds_ok) {
    throw std::invalid_argument(
        "limitRates: needs finite rates, bounds > 0 (or infinite) and dt > 0");
  }
  AccelLimited out;
  if (within(desired, previous, accel_previous, limits, dt)) {
    out.rates = desired;
    return out;
  }
  out.limited = true;
  // A zero desire keeps the direction of the motion and brakes it: s scales previous to 0.
  const bool stop = desired.norm() == 0.0;
  const Vector3 dir = stop ? previous : desired;
  const double target = stop ? 0.0 : 1.0;
  Interval iv = feasible(dir, previous, accel_previous, limits, dt, /*with_jerk=*/true);
  if (iv.empty()) {
    out.jerk_relaxed = true;
    iv = feasible(dir, previous, accel_previous, limits, dt, /*with_jerk=*/false);
  }
  if (!iv.empty()) {
    const double s = std::clamp(target, iv.lo, iv.hi);  // as near the command as allowed
    out.acting = s == iv.lo ? iv.lo_by : iv.hi_by;
    out.scale = stop ? 0.0 : s;
    out.rates = s * dir;
    return out;
  }
  // None: the point s desired closest to previous in the accelerations' metric (a convex function
  // of s, minimised by golden-section search), reached as far as one period allows.
  auto excess = [&](double s) {
    double e = 0.0;
    for (int k = 0; k < limits.count; ++k) {
      const RateRow& r = limits.rows[static_cast<std::size_t>(k)];
      if (std::isfinite(r.accel)) {
        e = std::max(e, std::abs(r.c.dot(s * desired - previous)) / (r.accel * dt));
      }
    }
    return e;
  };
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double a = 0.0, b = 1.0;
  for (int k = 0; k < 60; ++k) {
    const double c = b - g * (b - a), d = a + g * (b - a);
    if (excess(c) <= excess(d)) {
      b = d;
    } else {
      a = c;
    }
  }
  const double s = 0.5 * (a + b);
  out.rates = previous + (s * desired - previous) / std::max(excess(s), 1.0);
  out.scale = s;
  out.jerk_relaxed = true;
  out.acting = Bound::kAxisAccel;
  for (int k = 0; k < limits.count; ++k) {  // the row that is at its bound says which
    const RateRow& r = limits.rows[static_cast<std::size_t>(k)];
    if (std::isfinite(r.accel) &&
        std::abs(r.c.dot(out.rates - previous)) >= r.accel * dt * (1.0 - 1e-9)) {
      out.acting = r.accel_bound;
      break;
    }
  }
  // Kept when the step lies along the command (or, for a zero command, along the motion).
  out.direction_kept = out.rates.norm() == 0.0 ||
                       (out.rates.normalized() - dir.normalized()).cwiseAbs().maxCoeff() < 1e-9;
  return out;
}

AccelLimited limitAxisAcceleration(const Vector3& desired, const Vector3& previous,
                                   const Vector3& accel_max, double dt) {
  if (!(accel_max.minCoeff() > 0.0) || !accel_max.allFinite()) {
    throw std::invalid_argument("limitAxisAcceleration: needs accel_max > 0");
  }
  return limitRates(desired, previous, Vector3::Zero(),
                    axisLimits(accel_max, Vector3::Constant(kInf)), dt);
}

}  // namespace odd::drive
