#include "offset_diff_drive/speed_profile.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace odd {

TrapezoidalProfile::TrapezoidalProfile(double length, double v0, double v_max, double a_max)
    : length_(length), v0_(v0) {
  if (!(length >= 0.0 && std::isfinite(length) && v0 >= 0.0 && std::isfinite(v0) && v_max > 0.0 &&
        std::isfinite(v_max) && a_max > 0.0 && std::isfinite(a_max))) {
    throw std::invalid_argument(
        "TrapezoidalProfile: needs length >= 0, v0 >= 0, v_max > 0, a_max > 0, all finite");
  }
  const double stop = v0 * v0 / (2.0 * a_max);
  if (stop > length) {  // cannot stop in time within the limit: brake harder, straight away
    within_limits_ = false;
    v_peak_ = v0;
    a3_ = length > 0.0 ? v0 * v0 / (2.0 * length) : 0.0;
    t3_ = a3_ > 0.0 ? v0 / a3_ : 0.0;
    return;
  }
  // Largest peak for which the first and last phases fit: (vp^2 - v0^2 + vp^2) / (2a) <= L.
  v_peak_ = std::min(v_max, std::sqrt(a_max * length + 0.5 * v0 * v0));
  if (v0 > v_max) v_peak_ = v_max;  // slow down to the limit first
  a1_ = v_peak_ >= v0 ? a_max : -a_max;
  a3_ = a_max;
  t1_ = std::abs(v_peak_ - v0) / a_max;
  t3_ = v_peak_ / a_max;
  const double d1 = (v_peak_ * v_peak_ - v0 * v0) / (2.0 * a1_);
  const double d3 = v_peak_ * v_peak_ / (2.0 * a_max);
  t2_ = std::max(0.0, length - d1 - d3) / v_peak_;
}

double TrapezoidalProfile::v(double t) const {
  if (t < 0.0) return 0.0;
  if (t < t1_) return v0_ + a1_ * t;
  if (t < t1_ + t2_) return v_peak_;
  const double td = t - t1_ - t2_;
  return td < t3_ ? std::max(0.0, v_peak_ - a3_ * td) : 0.0;
}

double TrapezoidalProfile::a(double t) const {
  if (t < 0.0) return 0.0;
  if (t < t1_) return a1_;
  if (t < t1_ + t2_) return 0.0;
  return t < t1_ + t2_ + t3_ ? -a3_ : 0.0;
}

double TrapezoidalProfile::s(double t) const {
  if (t <= 0.0) return 0.0;
  const double tt1 = std::min(t, t1_);
  double s = v0_ * tt1 + 0.5 * a1_ * tt1 * tt1;
  if (t > t1_) s += v_peak_ * (std::min(t, t1_ + t2_) - t1_);
  if (t > t1_ + t2_) {
    const double td = std::min(t - t1_ - t2_, t3_);
    s += v_peak_ * td - 0.5 * a3_ * td * td;
  }
  return std::clamp(s, 0.0, length_);
}

}  // namespace odd
