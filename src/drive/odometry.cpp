#include "offset_diff_drive/drive/odometry.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace odd::drive {

void OdometrySettings::validate() const {
  for (int i = 0; i < 3; ++i) requirePositive(spike_rate[i], "odometry", "spike_rate");
  if (!(rebaseline_after >= 1)) throw config::Error("odometry: 'rebaseline_after' must be >= 1");
  if (!std::isfinite(initial_beta)) throw config::Error("odometry: 'initial_beta' must be finite");
  if (!(velocity_window >= 1)) throw config::Error("odometry: 'velocity_window' must be >= 1");
  requirePositive(wheel_radius_multiplier, "odometry", "wheel_radius_multiplier");
  requirePositive(wheel_separation_multiplier, "odometry", "wheel_separation_multiplier");
}

Odometry::Odometry(const RobotParams& p, const OdometrySettings& s) : p_(p), s_(s) {
  p_.validate();
  s_.validate();
  p_.R *= s_.wheel_radius_multiplier;  // the odometry's own calibration
  p_.d2 *= s_.wheel_separation_multiplier;
  q_ = Configuration::fromPose(0, 0, 0, 0, s_.initial_beta);
  window_.resize(static_cast<std::size_t>(s_.velocity_window));
}

void Odometry::advance(const Vector3& rates, double dt) {
  const Vec2 p0 = q_.p();
  const double theta0 = q_.q[kThetaP];
  // The axes turned at constant rates over the interval, as the PLC holds them: an exact arc.
  q_ = stepAxes(p_, q_, rates, dt);
  Interval& in = window_[next_];
  in.dt = dt;
  in.d_odom = q_.p() - p0;
  in.d_theta = q_.q[kThetaP] - theta0;
  in.d_base = rotate(in.d_odom, -(theta0 + 0.5 * in.d_theta));
  next_ = (next_ + 1) % window_.size();
  filled_ = std::min(filled_ + 1, window_.size());
  Interval sum;
  for (std::size_t i = 0; i < filled_; ++i) {
    sum.dt += window_[i].dt;
    sum.d_odom += window_[i].d_odom;
    sum.d_base += window_[i].d_base;
    sum.d_theta += window_[i].d_theta;
  }
  v_ = sum.d_odom / sum.dt;
  wp_ = sum.d_theta / sum.dt;
  twist_ = Vector3(sum.d_base.x() / sum.dt, sum.d_base.y() / sum.dt, wp_);
}

void Odometry::integrateCommand(double t, const Vector3& rates) {
  if (!s_.open_loop) return;
  if (have_command_t_ && t > command_t_ && rates.allFinite()) {
    advance(rates, t - command_t_);
    rates_ = rates;
  }
  command_t_ = t;
  have_command_t_ = true;
  started_ = true;
}

void Odometry::baseline(double t, std::uint32_t session, const Vector3& axes,
                        std::optional<double> caster) {
  t_ = t;
  session_ = session;
  axes_ = axes;
  v_ = Vec2::Zero();
  wp_ = 0.0;
  twist_ = Vector3::Zero();
  filled_ = next_ = 0;  // the window starts again with the new baseline
  rates_ = Vector3::Zero();
  spikes_in_row_ = 0;
  // The pose stays (at first the odom origin, theta_p = 0); the axes are taken as they are, and
  // the chassis heading follows from theta_p and the measured phi (open loop: its own).
  if (!s_.open_loop) {
    q_.q[kAlphaL] = axes[0];
    q_.q[kAlphaR] = axes[1];
    q_.q[kPhi] = axes[2];
  }
  if (caster) q_.q[kBeta] = *caster;
  caster_measured_ = caster.has_value();
  started_ = true;
}

SampleResult Odometry::update(double t, std::uint32_t session, const Vector3& axes,
                              std::optional<double> caster) {
  if (!std::isfinite(t) || !axes.allFinite() || (caster && !std::isfinite(*caster))) {
    ++counters_.non_finite;
    return SampleResult::kNonFinite;
  }
  if (!started_ || session != session_) {
    baseline(t, session, axes, caster);
    return SampleResult::kBaseline;
  }
  const double dt = t - t_;
  if (!(dt > 0.0)) {
    ++counters_.not_newer;
    return SampleResult::kNotNewer;
  }
  const Vector3 rates = (axes - axes_) / dt;
  if ((rates.array().abs() > s_.spike_rate.array()).any()) {
    ++counters_.spikes;
    if (++spikes_in_row_ >= s_.rebaseline_after) {
      ++counters_.rebaselines;
      baseline(t, session, axes, caster);
      return SampleResult::kRebaselined;
    }
    return SampleResult::kSpike;
  }
  spikes_in_row_ = 0;
  if (!s_.open_loop) {
    advance(rates, dt);
    q_.q[kAlphaL] = axes[0];  // the measured values, not their integral (equal up to rounding)
    q_.q[kAlphaR] = axes[1];
    q_.q[kPhi] = axes[2];
    rates_ = rates;
  }
  if (caster) q_.q[kBeta] = *caster;
  caster_measured_ = caster.has_value();
  axes_ = axes;
  t_ = t;
  ++counters_.accepted;
  return SampleResult::kAccepted;
}

void Odometry::set(double x, double y, double theta_p) {
  q_.q[kX] = x;
  q_.q[kY] = y;
  q_.q[kThetaP] = theta_p;  // the chassis turns with it: theta_c = theta_p - phi
}


}  // namespace odd::drive
