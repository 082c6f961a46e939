#include "offset_diff_drive/drive/odometry.h"

#include <cmath>
#include <string>

namespace odd::drive {

void OdometrySettings::validate() const {
  for (int i = 0; i < 3; ++i) requirePositive(spike_rate[i], "odometry", "spike_rate");
  if (!(rebaseline_after >= 1)) throw ConfigError("odometry: 'rebaseline_after' must be >= 1");
  if (!std::isfinite(initial_beta)) throw ConfigError("odometry: 'initial_beta' must be finite");
}

Odometry::Odometry(const RobotParams& p, const OdometrySettings& s) : p_(p), s_(s) {
  p_.validate();
  s_.validate();
  q_ = Configuration::fromPose(0, 0, 0, 0, s_.initial_beta);
}

void Odometry::baseline(double t, std::uint32_t session, const Vector3& axes,
                        std::optional<double> caster) {
  t_ = t;
  session_ = session;
  axes_ = axes;
  v_ = Vec2::Zero();
  wp_ = 0.0;
  rates_ = Vector3::Zero();
  spikes_in_row_ = 0;
  // The pose stays (at first the odom origin, theta_p = 0); the axes are taken as they are, and
  // the chassis heading follows from theta_p and the measured phi.
  q_.q[kAlphaL] = axes[0];
  q_.q[kAlphaR] = axes[1];
  q_.q[kPhi] = axes[2];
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
  const Vec2 p0 = q_.p();
  const double theta_p0 = q_.q[kThetaP];
  // The axes turned at constant rates over the interval, as the PLC holds them: an exact arc.
  q_ = stepAxes(p_, q_, rates, dt);
  q_.q[kAlphaL] = axes[0];  // the measured values, not their integral (equal up to rounding)
  q_.q[kAlphaR] = axes[1];
  q_.q[kPhi] = axes[2];
  if (caster) q_.q[kBeta] = *caster;
  caster_measured_ = caster.has_value();
  v_ = (q_.p() - p0) / dt;
  wp_ = (q_.q[kThetaP] - theta_p0) / dt;
  rates_ = rates;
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

Vector3 Odometry::twistBase() const {
  const Vec2 v = rotate(v_, -q_.q[kThetaP]);
  return Vector3(v.x(), v.y(), wp_);
}

}  // namespace odd::drive
