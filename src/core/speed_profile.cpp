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

namespace odd {
namespace {

double checked(double x, double s) {
  if (!(x > 0.0 && std::isfinite(x))) {
    throw std::invalid_argument("BoundedProfile: a limit at s = " + std::to_string(s) +
                                " m is not positive and finite");
  }
  return x;
}

}  // namespace

BoundedProfile::BoundedProfile(double length, double v0, double ds, const SpeedAt& v_max,
                               const AccelerationsAt& accelerations) {
  if (!(length >= 0.0 && std::isfinite(length) && v0 >= 0.0 && std::isfinite(v0) && ds > 0.0 &&
        std::isfinite(ds))) {
    throw std::invalid_argument("BoundedProfile: needs length >= 0, v0 >= 0, ds > 0, all finite");
  }
  const size_t n = length > 0.0 ? static_cast<size_t>(std::ceil(length / ds)) : 0;
  const double h = n > 0 ? length / n : 0.0;
  s_.resize(n + 1);
  for (size_t i = 0; i <= n; ++i) s_[i] = i == n ? length : i * h;
  std::vector<double> cap(n + 1), fwd(n + 1), bwd(n + 1), accel(n + 1), decel(n + 1);
  for (size_t i = 0; i <= n; ++i) cap[i] = checked(v_max(s_[i]), s_[i]);
  // Forward from v0 at the acceleration allowed at each sample's speed; backward from rest.
  fwd[0] = v0;
  for (size_t i = 0; i < n; ++i) {
    accel[i] = checked(accelerations(s_[i], fwd[i]).accel, s_[i]);
    fwd[i + 1] = std::min(cap[i + 1], std::sqrt(fwd[i] * fwd[i] + 2.0 * accel[i] * h));
  }
  bwd[n] = 0.0;
  for (size_t i = n; i-- > 0;) {
    decel[i] = checked(accelerations(s_[i + 1], bwd[i + 1]).decel, s_[i + 1]);
    bwd[i] = std::min(cap[i], std::sqrt(bwd[i + 1] * bwd[i + 1] + 2.0 * decel[i] * h));
  }
  v_.resize(n + 1);
  v_[0] = v0;
  for (size_t i = 1; i <= n; ++i) v_[i] = std::min(fwd[i], bwd[i]);
  within_limits_ = !(v0 > cap[0]) && !(v0 > bwd[0]);
  t_.assign(1, 0.0);
  steps_.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const double w0 = v_[i], w1 = v_[i + 1];
    Step st;
    st.a = accel[i];
    // Too fast to slow down within the step (from v0 only): braking harder than allowed.
    st.d = std::max(decel[i], (w0 * w0 - w1 * w1) / (2.0 * h));
    // v^2 is the least of the rise from w0, the fall to w1 and the larger of the ends' limits.
    const double x =
        std::clamp((w1 * w1 - w0 * w0 + 2.0 * st.d * h) / (2.0 * (st.a + st.d)), 0.0, h);
    const double top2 =
        std::min(std::pow(std::max({cap[i], cap[i + 1], w0, w1}), 2), w0 * w0 + 2.0 * st.a * x);
    st.top = std::sqrt(std::max({top2, w0 * w0, w1 * w1}));
    st.x1 = (st.top * st.top - w0 * w0) / (2.0 * st.a);
    const double x3 = (st.top * st.top - w1 * w1) / (2.0 * st.d);
    st.x2 = std::max(0.0, h - st.x1 - x3);
    st.t1 = (st.top - w0) / st.a;
    st.t2 = st.x2 / st.top;
    st.t3 = (st.top - w1) / st.d;
    steps_.push_back(st);
    t_.push_back(t_.back() + st.t1 + st.t2 + st.t3);
  }
}

double BoundedProfile::at(size_t i, double tau, bool speed) const {
  const Step& st = steps_[i];
  const double w0 = v_[i];
  if (tau < st.t1) return speed ? w0 + st.a * tau : w0 * tau + 0.5 * st.a * tau * tau;
  tau -= st.t1;
  if (tau < st.t2) return speed ? st.top : st.x1 + st.top * tau;
  tau = std::min(tau - st.t2, st.t3);
  return speed ? st.top - st.d * tau : st.x1 + st.x2 + st.top * tau - 0.5 * st.d * tau * tau;
}

double BoundedProfile::s(double t) const {
  if (t <= 0.0) return 0.0;
  if (t >= duration()) return length();
  const size_t i = std::upper_bound(t_.begin(), t_.end(), t) - t_.begin() - 1;
  return std::clamp(s_[i] + at(i, t - t_[i], false), s_[i], s_[i + 1]);
}

double BoundedProfile::v(double t) const {
  if (t < 0.0 || t >= duration()) return 0.0;
  const size_t i = std::upper_bound(t_.begin(), t_.end(), t) - t_.begin() - 1;
  return std::max(0.0, at(i, t - t_[i], true));
}

}  // namespace odd
